#pragma once
// Per-pixel accumulation of sample sums, in double precision, pass by pass.
// Adding the same tile results in the same pass order always gives the same
// bits: each pixel's sum is (((pass0) + pass1) + pass2) ... whatever the tiles.
#include <cstdint>
#include <vector>
#include "image_write.h"
#include "tiling.h"

namespace tessera {

class Film {
 public:
  Film() = default;
  Film(int width, int height);
  // A checkpoint's film. Throws std::invalid_argument if the sizes do not match.
  Film(int width, int height, std::vector<double> sum, std::vector<double> sumSq, std::vector<uint32_t> counts,
       uint64_t nonFinite);

  // Adds one tile of one pass. Throws std::invalid_argument if the tile does not fit.
  void add(const TileResult& tile);

  int width() const { return width_; }
  int height() const { return height_; }
  uint32_t samples(int x, int y) const { return counts_[size_t(y) * width_ + x]; }
  uint32_t minSamples() const;
  uint64_t nonFinite() const { return nonFinite_; }

  std::vector<float> mean() const;                // 3 per pixel
  std::vector<float> varianceOfMean() const;      // 3 per pixel, sample variance / n
  // Mean over pixels of the estimated relative variance of the pixel means:
  // an error estimate that needs no reference image.
  double estimatedRelativeError() const;
  ExrLayers toExr(bool withVariance) const;

  const std::vector<double>& sums() const { return sum_; }
  const std::vector<double>& sumSquares() const { return sumSq_; }
  const std::vector<uint32_t>& counts() const { return counts_; }

 private:
  int width_ = 0, height_ = 0;
  std::vector<double> sum_, sumSq_;
  std::vector<uint32_t> counts_;
  uint64_t nonFinite_ = 0;
};

}  // namespace tessera
