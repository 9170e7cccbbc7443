#pragma once
// Many paths advanced together, one vertex at a time, so that their rays
// reach Embree in packets (Scene::intersectPacket / occludedPacket) instead
// of one by one. Each path goes through exactly the steps pathRadiance takes
// with it, in the same order, and packet traversal gives each ray the hit a
// one-ray call gives: every sample's radiance is the same bits either way.
#include <cstddef>

#include "integrator.h"

namespace tessera {

// Runs paths[0, count), started on camera rays, until every one has ended;
// path i draws its numbers from samplers[i]. Their radiance is left in the
// states.
void traceWave(const Scene& scene, const IntegratorSettings& settings, PathState* paths, Sampler* samplers,
               size_t count, PathCounters& counters);

}  // namespace tessera
