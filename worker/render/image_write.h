#pragma once
// Writing renders: OpenEXR (float32, zip) through OpenEXR itself and 8-bit
// sRGB PNG through libpng. Kept apart from image reading (OpenImageIO) so
// that the server, which only writes, does not load OpenImageIO's hundreds
// of plugin libraries (about 120 MB of resident memory).
#include <map>
#include <string>
#include <vector>

namespace tessera {

struct ExrLayers {
  int width = 0, height = 0;
  std::vector<float> rgb;          // mean radiance, 3 per pixel
  std::vector<float> variance;     // optional: variance of the mean, 3 per pixel
  std::vector<float> sampleCount;  // optional: samples per pixel
  std::map<std::string, std::string> metadata;  // string attributes, stored as "tessera:<key>"
};

// The EXR file's bytes (float32, zip).
std::string encodeExr(const ExrLayers& layers);
// Both throw std::runtime_error naming the path.
void writeExr(const std::string& path, const ExrLayers& layers);
void writePng(const std::string& path, int width, int height, const std::vector<float>& rgb, float exposure);
// The PNG file's bytes: linear RGB x 2^exposure, clamped, sRGB-encoded.
std::vector<unsigned char> encodePng(int width, int height, const std::vector<float>& rgb, float exposure);

float linearToSrgb(float v);
float srgbToLinear(float v);

}  // namespace tessera
