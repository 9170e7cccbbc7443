// What every decoder of image_decoders.h fails and sizes with.
#include "image_decoders.h"

namespace tessera::decode {

ImageReadResult openFailure(const std::string& why) {
  ImageReadResult r;
  r.error = "cannot open image: " + why;
  return r;
}

ImageReadResult decodeFailure(const std::string& why) {
  ImageReadResult r;
  r.error = "cannot decode image: " + (why.empty() ? std::string("truncated or corrupt") : why);
  return r;
}

ImageReadResult sized(long long width, long long height, int channels) {
  ImageReadResult r;
  if (std::string problem = imageSizeProblem(width, height, channels); !problem.empty()) {
    r.error = problem;
    return r;
  }
  r.image.width = int(width);
  r.image.height = int(height);
  r.image.channels = channels;
  r.image.pixels.resize(size_t(width) * size_t(height) * size_t(channels));
  return r;
}

}  // namespace tessera::decode
