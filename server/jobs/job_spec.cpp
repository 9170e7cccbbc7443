#include "job_spec.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "service_error.h"
#include "render/tiling.h"
#include "storage/asset_store.h"

namespace tessera {

namespace {

using json = nlohmann::json;

const json* field(const json& body, const char* name) {
  auto it = body.find(name);
  return it == body.end() || it->is_null() ? nullptr : &*it;
}

long long integer(const json& body, const char* name, long long fallback, long long lo, long long hi, bool required = false) {
  const json* v = field(body, name);
  if (!v) {
    if (required) throw badRequest(std::string("'") + name + "' is required");
    return fallback;
  }
  if (v->is_number_float()) {
    const double d = v->get<double>();
    if (!std::isfinite(d) || d != std::floor(d)) throw unprocessable(std::string("'") + name + "' must be an integer");
    if (d < double(lo) || d > double(hi))
      throw unprocessable(std::string("'") + name + "' must be between " + std::to_string(lo) + " and " + std::to_string(hi));
    return (long long)d;
  }
  if (!v->is_number_integer()) throw badRequest(std::string("'") + name + "' must be an integer");
  if (v->is_number_unsigned() && v->get<unsigned long long>() > (unsigned long long)hi)
    throw unprocessable(std::string("'") + name + "' must be between " + std::to_string(lo) + " and " + std::to_string(hi));
  const long long x = v->get<long long>();
  if (x < lo || x > hi)
    throw unprocessable(std::string("'") + name + "' must be between " + std::to_string(lo) + " and " + std::to_string(hi));
  return x;
}

double real(const json& body, const char* name, double fallback) {
  const json* v = field(body, name);
  if (!v) return fallback;
  if (!v->is_number()) throw badRequest(std::string("'") + name + "' must be a number");
  const double d = v->get<double>();
  // Workers take it as a float: a double beyond float's range would become inf there.
  if (!std::isfinite(d) || std::abs(d) > double(std::numeric_limits<float>::max()))
    throw unprocessable(std::string("'") + name + "' must be finite in single precision");
  return d;
}

std::string text(const json& body, const char* name, const std::string& fallback, bool required = false) {
  const json* v = field(body, name);
  if (!v) {
    if (required) throw badRequest(std::string("'") + name + "' is required");
    return fallback;
  }
  if (!v->is_string()) throw badRequest(std::string("'") + name + "' must be a string");
  return v->get<std::string>();
}

bool boolean(const json& body, const char* name, bool fallback) {
  const json* v = field(body, name);
  if (!v) return fallback;
  if (!v->is_boolean()) throw unprocessable(std::string("'") + name + "' must be true or false");
  return v->get<bool>();
}

std::string oneOf(const std::string& value, const char* name, std::initializer_list<const char*> allowed) {
  std::string list;
  for (const char* a : allowed) {
    if (value == a) return value;
    list += std::string(list.empty() ? "" : ", ") + a;
  }
  throw unprocessable(std::string("unknown ") + name + " '" + value + "' (" + list + ")");
}

std::array<double, 3> vector3(const json& cam, const char* name, std::optional<std::array<double, 3>> fallback) {
  const json* v = field(cam, name);
  if (!v) {
    if (fallback) return *fallback;
    throw badRequest(std::string("'camera.") + name + "' is required");
  }
  if (!v->is_array() || v->size() != 3) throw badRequest(std::string("'camera.") + name + "' must be [x, y, z]");
  std::array<double, 3> out;
  for (size_t i = 0; i < 3; ++i) {
    if (!(*v)[i].is_number()) throw badRequest(std::string("'camera.") + name + "' must hold numbers");
    out[i] = (*v)[i].get<double>();
    if (!std::isfinite(out[i]) || std::abs(out[i]) > 1e12) throw unprocessable(std::string("'camera.") + name + "' must be finite and within +-1e12");
  }
  return out;
}

JobCamera parseCamera(const json& cam) {
  if (!cam.is_object()) throw badRequest("'camera' must be an object {position, look_at, up?, yfov_deg?}");
  for (auto it = cam.begin(); it != cam.end(); ++it)
    if (it.key() != "position" && it.key() != "look_at" && it.key() != "up" && it.key() != "yfov_deg")
      throw unprocessable("unknown field 'camera." + it.key() + "'");
  JobCamera c;
  c.position = vector3(cam, "position", std::nullopt);
  c.lookAt = vector3(cam, "look_at", std::nullopt);
  c.up = vector3(cam, "up", std::array<double, 3>{0, 1, 0});
  c.yfovDeg = real(cam, "yfov_deg", 45.0);
  if (!(c.yfovDeg > 0.0 && c.yfovDeg < 180.0)) throw unprocessable("'camera.yfov_deg' must be between 0 and 180");
  // In single precision, as the workers build the camera: points that
  // differ as doubles can coincide as floats, and the view direction
  // between them would be NaN.
  float d2 = 0, u2 = 0;
  for (int i = 0; i < 3; ++i) {
    const float d = float(c.lookAt[i]) - float(c.position[i]), u = float(c.up[i]);
    d2 += d * d;
    u2 += u * u;
  }
  if (!(d2 > 0)) throw unprocessable("'camera.look_at' must differ from 'camera.position'");
  if (!(u2 > 0)) throw unprocessable("'camera.up' must not be zero");
  return c;
}

// The worker's own limits on a probe (worker/render/environment.cpp), known
// here from the upload's statistics: a job that would only fail on a worker
// is a 422 now. A probe stored by an older server has no statistics.
void checkProbeIntensity(const JobSpec& s, const ProbeInfo& probe) {
  const double k = double(float(s.probeIntensity));
  char text[200];
  if (probe.brightestTexel * k > double(std::numeric_limits<float>::max())) {
    std::snprintf(text, sizeof text, "'probe_intensity' %g times the probe's brightest texel (%g) overflows single precision",
                  s.probeIntensity, probe.brightestTexel);
    throw unprocessable(text);
  }
  const std::string mapping = s.probeMapping.empty() ? probe.mapping : s.probeMapping;
  const auto integral = probe.luminanceIntegral.find(mapping);
  // The worker refuses past 1e32; its float products may round the other way at the very edge.
  constexpr double kMaxIntegratedLuminance = 1e32 * (1.0 - 1e-5);
  if (integral != probe.luminanceIntegral.end() && integral->second * k > kMaxIntegratedLuminance) {
    std::snprintf(text, sizeof text, "'probe_intensity' %g makes the probe's luminance integrate to %g over the sphere, "
                  "too bright to render in single precision (at most 1e32)", s.probeIntensity, integral->second * k);
    throw unprocessable(text);
  }
}

}  // namespace

json JobSpec::toJson() const {
  json j = {{"scene", scene}, {"width", width}, {"height", height}, {"spp", spp}, {"strategy", strategy},
            {"mis_heuristic", misHeuristic}, {"sampler", sampler}, {"seed", seed}, {"tile", tile},
            {"priority", priority}, {"max_depth", maxDepth}, {"rr_depth", rrDepth}, {"light_units", lightUnits},
            {"light_sampler", lightSampler},
            {"mis_compensation", misCompensation},
            {"triangle_sampling", triangleSampling},
            {"mis_allocation", misAllocation}};
  // Only when set: a fixed-spp job's persisted spec reads as it always did.
  if (targetError > 0) j["target_error"] = targetError;
  if (timeLimitSeconds > 0) j["time_limit_s"] = timeLimitSeconds;
  if (camera)
    j["camera"] = {{"position", camera->position}, {"look_at", camera->lookAt}, {"up", camera->up}, {"yfov_deg", camera->yfovDeg}};
  if (!probe.empty()) {
    j["probe"] = probe;
    j["probe_mapping"] = probeMapping.empty() ? json(nullptr) : json(probeMapping);
    j["probe_rotation_deg"] = probeRotationDeg;
    j["probe_intensity"] = probeIntensity;
  }
  return j;
}

JobSpec JobSpec::parse(const json& body, const JobLimits& limits, const AssetStore& assets) {
  if (!body.is_object()) throw badRequest("the job must be a JSON object");
  static const std::set<std::string> known = {"scene", "probe", "width", "height", "spp", "strategy", "mis_heuristic",
                                              "sampler", "seed", "tile", "camera", "probe_mapping",
                                              "probe_rotation_deg", "probe_intensity", "priority", "max_depth", "rr_depth",
                                              "light_units", "light_sampler", "mis_compensation",
                                              "triangle_sampling", "mis_allocation", "target_error",
                                              "time_limit_s"};
  for (auto it = body.begin(); it != body.end(); ++it)
    if (!known.count(it.key())) throw unprocessable("unknown field '" + it.key() + "'");

  JobSpec s;
  s.scene = text(body, "scene", "", true);
  if (!assets.scene(s.scene)) throw notFound("scene '" + s.scene + "' does not exist");
  s.probe = text(body, "probe", "");
  if (!s.probe.empty() && !assets.probe(s.probe)) throw notFound("probe '" + s.probe + "' does not exist");
  s.width = int(integer(body, "width", 0, 1, limits.maxWidth, true));
  s.height = int(integer(body, "height", 0, 1, limits.maxHeight, true));
  s.spp = uint32_t(integer(body, "spp", 0, 1, limits.maxSpp, true));
  if (uint64_t(s.width) * uint64_t(s.height) * s.spp > limits.maxSamplesTotal)
    throw unprocessable("width x height x spp exceeds the limit of " + std::to_string(limits.maxSamplesTotal) + " samples");
  s.strategy = oneOf(text(body, "strategy", "mis"), "strategy", {"mis", "bsdf", "light"});
  s.misHeuristic = oneOf(text(body, "mis_heuristic", "balance"), "mis_heuristic", {"balance", "power"});
  s.sampler = oneOf(text(body, "sampler", "sobol"), "sampler", {"sobol", "independent"});
  s.seed = uint64_t(integer(body, "seed", 0, 0, (1LL << 62)));
  s.tile = int(integer(body, "tile", 32, 8, 256));
  s.priority = int(integer(body, "priority", 0, -1000000, 1000000));
  s.maxDepth = int(integer(body, "max_depth", 256, 0, 100000));
  s.rrDepth = int(integer(body, "rr_depth", 3, 0, 100000));
  s.lightSampler = oneOf(text(body, "light_sampler", "power"), "light_sampler", {"power", "tree"});
  s.lightUnits = oneOf(text(body, "light_units", "photometric"), "light_units", {"photometric", "watts"});
  s.misCompensation = boolean(body, "mis_compensation", true);
  s.triangleSampling = oneOf(text(body, "triangle_sampling", "auto"), "triangle_sampling", {"area", "solid_angle", "auto"});
  s.misAllocation = oneOf(text(body, "mis_allocation", "even"), "mis_allocation", {"even", "adaptive"});
  s.targetError = real(body, "target_error", 0.0);
  if (field(body, "target_error") && !(s.targetError >= 1e-9 && s.targetError <= 1.0))
    throw unprocessable("'target_error' must be a relative MSE in [1e-9, 1] (e.g. 1e-3)");
  // Its pilot picks a rate per 8x8 block from both halves' samples, which
  // would tie each half's stopping to its own samples (docs/adaptive.md).
  if (s.targetError > 0 && s.misAllocation == "adaptive")
    throw unprocessable("'target_error' cannot be combined with 'mis_allocation' 'adaptive'");
  // It decides per 8x8 block of the image: another tile size would clip
  // blocks into strips too small to decide on, which run to the cap.
  if (s.targetError > 0 && s.tile % kDecisionBlock != 0)
    throw unprocessable("'tile' must be a multiple of 8 with 'target_error' (it decides per 8x8 block of pixels)");
  s.timeLimitSeconds = real(body, "time_limit_s", 0.0);
  if (field(body, "time_limit_s") && !(s.timeLimitSeconds > 0 && s.timeLimitSeconds <= 30.0 * 86400.0))
    throw unprocessable("'time_limit_s' must be in (0, 2592000] seconds");
  const std::string mapping = text(body, "probe_mapping", "");
  if (!mapping.empty()) {
    s.probeMapping = oneOf(mapping, "probe_mapping", {"latlong", "angular"});
    // The upload recorded the probe's size: a mapping it cannot take is known now, not when a worker fails.
    if (const auto probe = s.probe.empty() ? std::nullopt : assets.probe(s.probe)) {
      const int w = probe->width, h = probe->height;
      const std::string size = std::to_string(w) + "x" + std::to_string(h);
      if (mapping == "angular" && w != h)
        throw unprocessable("probe_mapping 'angular' needs a square probe; probe '" + s.probe + "' is " + size);
      if (mapping == "latlong" && w != 2 * h && !(w == 1 && h == 1))
        throw unprocessable("probe_mapping 'latlong' needs a 2:1 probe; probe '" + s.probe + "' is " + size);
    }
  }
  s.probeRotationDeg = real(body, "probe_rotation_deg", 0.0);
  s.probeIntensity = real(body, "probe_intensity", 1.0);
  if (s.probeIntensity < 0) throw unprocessable("'probe_intensity' must be >= 0");
  if (const auto probe = s.probe.empty() ? std::nullopt : assets.probe(s.probe)) checkProbeIntensity(s, *probe);
  if (const json* cam = field(body, "camera")) s.camera = parseCamera(*cam);
  if (s.probe.empty() && (!mapping.empty() || field(body, "probe_rotation_deg") || field(body, "probe_intensity")))
    throw unprocessable("probe settings given without a 'probe'");
  return s;
}

}  // namespace tessera
