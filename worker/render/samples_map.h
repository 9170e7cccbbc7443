#pragma once
// Where the samples went: a heat map of samples per pixel, for a
// target-error render's PNG (the CLI's --samples-map, the service's
// samples.png). Colour runs dark blue (1 sample) through green to yellow (the
// cap) on a log2 scale, since the pass schedule doubles.
#include <cstdint>
#include <vector>

#include "film.h"

namespace tessera {

// Linear RGB, 3 per pixel, for encodePng at exposure 0. Pixels with no
// sample are black.
std::vector<float> samplesHeatMap(const Film& film, uint32_t cap);

}  // namespace tessera
