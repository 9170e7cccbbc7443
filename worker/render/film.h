#pragma once
// Per-pixel accumulation of sample sums, in double precision, pass by pass.
// Adding the same tile results in the same pass order always gives the same
// bits: each pixel's sum is (((pass0) + pass1) + pass2) ... whatever the tiles.
//
// Each addition also measures the error the pass leaves (PassError): the
// difference between the pass and the passes before it, two independent
// half-films of the pixel, the estimate of the error that both the events'
// error_estimate and a job's target_error mean (adaptive_sampling.h).
//
// A target-error job's two checkerboard halves of a block may stop at
// different passes: a half that stopped is still rendered (the other half's
// decisions need its estimate) but no longer counted in the image. For such
// a film `keepsRenderedSums()`: it keeps the sums of every rendered pass
// besides the image's.
#include <cstdint>
#include <vector>
#include "image_write.h"
#include "tiling.h"

namespace tessera {

// The two interleaved halves of the image's pixels: half 0 where x + y is even.
inline int pixelHalf(int x, int y) { return (x + y) & 1; }

// The half-film estimate of one pass of one block, per half: for each pixel
// channel, with A the mean of the n_A samples before the pass and B the mean
// of the pass's n_B, the squared error of the mean of all n = n_A + n_B is
// estimated by (A - B)^2 n_A n_B / n^2 (exact in expectation for independent
// samples), divided by (mean^2 + 1e-2) as relMSE weighs it.
struct PassError {
  double sum[2] = {0.0, 0.0};  // the terms, summed over the half's pixel channels
  uint32_t terms[2] = {0, 0};  // 0 for the first pass: nothing to compare with
  bool known(int half) const { return terms[half] > 0; }
  double mean(int half) const { return terms[half] ? sum[half] / terms[half] : 0.0; }
};

// Which halves a pass adds to the image.
struct CountedHalves {
  bool half[2] = {true, true};
};

class Film {
 public:
  Film() = default;
  Film(int width, int height, bool keepRenderedSums = false);
  // A checkpoint's film. Throws std::invalid_argument if the sizes do not match.
  Film(int width, int height, std::vector<double> sum, std::vector<double> sumSq, std::vector<uint32_t> counts,
       uint64_t nonFinite, std::vector<double> renderedSum = {});

  // Adds one tile of one pass, block by block (tiling.h's decision blocks):
  // in each, the halves `counted` names go into the image and every pixel
  // into the rendered sums; a block with neither was not rendered and is
  // left as it is. Empty `counted`: every half of every block. The sample
  // range must follow the passes already added to each rendered block (the
  // estimate takes n_A = its begin). Returns each block's estimate (unknown
  // for one not rendered). Throws std::invalid_argument if the tile does not fit.
  std::vector<PassError> add(const TileResult& tile, const std::vector<CountedHalves>& counted = {});

  int width() const { return width_; }
  int height() const { return height_; }
  uint32_t samples(int x, int y) const { return counts_[size_t(y) * width_ + x]; }
  uint32_t minSamples() const;
  uint64_t nonFinite() const { return nonFinite_; }
  bool keepsRenderedSums() const { return !renderedSum_.empty(); }

  std::vector<float> mean() const;                // 3 per pixel
  std::vector<float> varianceOfMean() const;      // 3 per pixel, sample variance / n
  ExrLayers toExr(bool withVariance) const;

  const std::vector<double>& sums() const { return sum_; }
  const std::vector<double>& sumSquares() const { return sumSq_; }
  const std::vector<uint32_t>& counts() const { return counts_; }
  // Every rendered pass's sums (the image's where no half ever stopped).
  const std::vector<double>& renderedSums() const { return keepsRenderedSums() ? renderedSum_ : sum_; }

 private:
  int width_ = 0, height_ = 0;
  std::vector<double> sum_, sumSq_;
  std::vector<uint32_t> counts_;
  std::vector<double> renderedSum_;  // empty unless halves may stop apart
  uint64_t nonFinite_ = 0;
};

}  // namespace tessera
