#pragma once
// The path tracer of seed DIGEST items 1-5 and 13, in three strategies that
// converge to the same image:
//   bsdf:  the slide's loop; emission is found only by BRDF-sampled rays.
//   light: next-event estimation only; emitters seen directly by camera rays
//          still count. Delta lights are found only this way.
//   mis:   both, weighted by the balance heuristic (or the power heuristic).
// Russian roulette at every vertex with survival probability rho (the
// surface's reflectance), whose effect on the BRDF technique's pdf
// (rho * p_brdf) is part of both MIS weights.
#include <optional>
#include <string>
#include "sampler.h"
#include "scene.h"

namespace tessera {

enum class Strategy { Mis, Bsdf, Light };
enum class MisHeuristic { Balance, Power };

std::optional<Strategy> parseStrategy(const std::string& name);
const char* strategyName(Strategy s);

struct IntegratorSettings {
  Strategy strategy = Strategy::Mis;
  MisHeuristic heuristic = MisHeuristic::Balance;
  // A safety net, not the termination rule (that is Russian roulette): paths
  // between surfaces of reflectance 1 would otherwise never end.
  int maxDepth = 256;
  // Vertices before this depth survive with probability 1; from it on, with
  // the reflectance (seed item 1). 0 gives the seed's loop exactly.
  int rrStartDepth = 3;
};

// Radiance along the camera ray, one sample.
Color pathRadiance(const Scene& scene, const IntegratorSettings& settings, const Ray& cameraRay, Sampler& sampler,
                   PathCounters& counters);

}  // namespace tessera
