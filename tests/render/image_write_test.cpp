// Writing renders: what is written reads back exactly, and a disk that
// refuses any byte of it is an error, never a short file that looks fine.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "render/image_io.h"
#include "render/image_write.h"

namespace tessera {
namespace {

ExrLayers smallImage(int width, int height) {
  ExrLayers layers;
  layers.width = width;
  layers.height = height;
  for (int i = 0; i < width * height * 3; ++i) layers.rgb.push_back(0.001f * float(i) + 0.25f);
  layers.sampleCount.assign(size_t(width) * height, 16.0f);
  layers.metadata["spp"] = "16";
  return layers;
}

TEST(ImageWrite, AnEncodedExrReadsBackBitForBit) {
  const ExrLayers layers = smallImage(7, 5);
  const std::string bytes = encodeExr(layers);
  const FloatImage image =
      readImageMemory(std::vector<unsigned char>(bytes.begin(), bytes.end()), "image.exr", "encoded EXR");
  ASSERT_EQ(image.width, 7);
  ASSERT_EQ(image.height, 5);
  ASSERT_GE(image.channels, 3);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(image.at(x, y, c), layers.rgb[(size_t(y) * 7 + x) * 3 + c]);
}

// /dev/full accepts the open and refuses every write with ENOSPC. OpenEXR
// writing the file itself took an 8x8 image's refusal silently: its last
// bytes go out as the file closes, where it ignores errors.
TEST(ImageWrite, ADiskThatRefusesTheBytesIsAnError) {
  for (int size : {1, 8, 64}) {
    EXPECT_THROW(writeExr("/dev/full", smallImage(size, size)), std::runtime_error) << size << "x" << size;
    EXPECT_THROW(writePng("/dev/full", size, size, smallImage(size, size).rgb, 0.0f), std::runtime_error)
        << size << "x" << size;
  }
}

}  // namespace
}  // namespace tessera
