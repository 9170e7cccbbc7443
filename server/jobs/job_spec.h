#pragma once
// A job as a client describes it (POST /api/v1/jobs), validated against the
// limits and the asset store. The same spec, persisted, restarts the job.
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace tessera {

class AssetStore;

struct JobLimits {
  int maxWidth = 8192, maxHeight = 8192;
  uint32_t maxSpp = 1u << 16;
  uint64_t maxSamplesTotal = uint64_t(1) << 36;  // width x height x spp
};

// "camera": {"position": [x,y,z], "look_at": [x,y,z], "up": [x,y,z]?, "yfov_deg": d?}
struct JobCamera {
  std::array<double, 3> position{}, lookAt{}, up{0, 1, 0};
  double yfovDeg = 45;
};

struct JobSpec {
  std::string scene, probe;
  int width = 0, height = 0;
  uint32_t spp = 0;
  std::string strategy = "mis", misHeuristic = "balance", sampler = "sobol";
  uint64_t seed = 0;
  int tile = 32;
  std::string probeMapping;  // "" = by aspect ratio
  double probeRotationDeg = 0, probeIntensity = 1;
  int priority = 0;
  int maxDepth = 256, rrDepth = 3;
  std::optional<JobCamera> camera;  // none: the scene's camera
  std::string lightUnits = "photometric";  // or "watts": how the scene's punctual lights are read
  std::string lightSampler = "power";      // or "tree": how next-event estimation picks a light
  bool misCompensation = true;  // "mis_compensation": MIS samples the probe's excess over its mean
  std::string triangleSampling = "auto";   // "area", "solid_angle" or "auto": how light sampling picks points on emissive triangles
  std::string misAllocation = "even";      // or "adaptive": MIS's light samples per vertex chosen per pixel block
  // "target_error": the image's estimated relMSE to aim at, each 8x8 block
  // stopping where more samples would lower it least, spp then being the
  // cap (worker/render/adaptive_sampling.h); 0: none.
  double targetError = 0;
  // "time_limit_s": the job ends done, with what it has, once it has run this long; 0: none.
  double timeLimitSeconds = 0;

  nlohmann::json toJson() const;
  // Throws ServiceError: 400 for malformed JSON or wrong types, 404 for unknown
  // asset ids, 422 for values out of range or unknown names.
  static JobSpec parse(const nlohmann::json& body, const JobLimits& limits, const AssetStore& assets);
};

}  // namespace tessera
