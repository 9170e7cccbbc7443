// OpenEXR as OpenImageIO 2.4's openexr plugin reads it (exrinput.cpp, the
// C++ API): part 0 over its data window, every channel as float, in
// OpenImageIO's channel order (by layer, then R G B ... A ... Z, then by
// name), through Debian's OpenEXR 3.1, which does the half to float.
#include <ImfArray.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImathBox.h>

#include <algorithm>
#include <memory>
#include <cstring>
#include <strings.h>
#include <vector>

#include "image_decoders.h"

namespace tessera::decode {

namespace {

// The upload, as an OpenEXR stream.
class MemoryStream : public Imf::IStream {
 public:
  explicit MemoryStream(Bytes in) : Imf::IStream("image.exr"), in_(in) {}
  bool read(char c[], int n) override {
    if (n < 0 || in_.size - at_ < size_t(n)) throw Iex::InputExc("early end of file");
    std::memcpy(c, in_.data + at_, size_t(n));
    at_ += size_t(n);
    return at_ < in_.size;
  }
  uint64_t tellg() override { return at_; }
  void seekg(uint64_t pos) override { at_ = std::min<uint64_t>(pos, in_.size); }
  void clear() override {}

 private:
  Bytes in_;
  size_t at_ = 0;
};

struct Channel {
  std::string name, layer, suffix;
  int special = 10000;
  Imf::PixelType type = Imf::HALF;
};

int specialIndex(const std::string& suffix, bool xyz) {
  static const char* const kPlain[] = {"R", "Red", "G", "Green", "B", "Blue", "Y", "real", "imag", "A", "Alpha",
                                       "AR", "RA", "AG", "GA", "AB", "BA", "Z", "Depth", "Zback"};
  static const char* const kXyz[] = {"R", "Red", "G", "Green", "B", "Blue", "X", "Y", "Z", "real", "imag", "A",
                                     "Alpha", "AR", "RA", "AG", "GA", "AB", "BA", "Depth", "Zback"};
  const auto find = [&](const auto& list) {
    for (size_t i = 0; i < std::size(list); ++i)
      if (strcasecmp(suffix.c_str(), list[i]) == 0) return int(i);
    return 10000;
  };
  return xyz ? find(kXyz) : find(kPlain);
}

// OpenImageIO's ChanNameHolder order.
std::vector<Channel> sortedChannels(const Imf::ChannelList& list) {
  std::vector<Channel> all;
  for (auto c = list.begin(); c != list.end(); ++c) {
    Channel ch;
    ch.name = c.name();
    const size_t dot = ch.name.rfind('.');
    ch.layer = dot == std::string::npos ? "" : ch.name.substr(0, dot);
    ch.suffix = dot == std::string::npos ? ch.name : ch.name.substr(dot + 1);
    ch.type = c.channel().type;
    all.push_back(ch);
  }
  std::sort(all.begin(), all.end(), [](const Channel& a, const Channel& b) { return a.layer < b.layer; });
  for (auto begin = all.begin(); begin != all.end();) {
    auto end = begin;
    while (end != all.end() && end->layer == begin->layer) ++end;
    const auto has = [&](const char* s) {
      return std::any_of(begin, end, [&](const Channel& c) { return strcasecmp(c.suffix.c_str(), s) == 0; });
    };
    const bool xyz = has("X") && (has("Y") || has("Z"));
    for (auto c = begin; c != end; ++c) c->special = specialIndex(c->suffix, xyz);
    std::sort(begin, end, [](const Channel& a, const Channel& b) {
      if (a.layer != b.layer) return a.layer < b.layer;
      if (a.special != b.special) return a.special < b.special;
      return a.suffix < b.suffix;
    });
    begin = end;
  }
  return all;
}

}  // namespace

ImageReadResult openExr(Bytes in) {
  MemoryStream stream(in);
  std::unique_ptr<Imf::InputFile> file;
  try {
    file = std::make_unique<Imf::InputFile>(stream);
  } catch (const std::exception& e) {
    return openFailure(std::string("not a valid openexr file (") + e.what() + ")");
  }
  const Imath::Box2i window = file->header().dataWindow();
  const long long width = (long long)window.max.x - window.min.x + 1, height = (long long)window.max.y - window.min.y + 1;
  const std::vector<Channel> channels = sortedChannels(file->header().channels());
  if (channels.empty()) return openFailure("not a valid openexr file (No channels found)");
  ImageReadResult r = sized(width, height, int(channels.size()));
  if (!r.error.empty()) return r;
  const size_t nc = channels.size();
  // The frame buffer's origin is the data window's corner: pixel (min.x, min.y) is element 0.
  char* base = reinterpret_cast<char*>(r.image.pixels.data()) -
               (ptrdiff_t(window.min.x) + ptrdiff_t(window.min.y) * width) * ptrdiff_t(nc * sizeof(float));
  // HALF and FLOAT channels straight into the image (OpenEXR's half to float
  // is exact); UINT ones apart, then scaled as OpenImageIO converts integers
  // to float: v * (1 / 2^32-1) in double (found with a hand-made UINT file).
  Imf::FrameBuffer fb;
  std::vector<std::vector<uint32_t>> integers(nc);
  const size_t pixels = size_t(width) * size_t(height);
  for (size_t c = 0; c < nc; ++c) {
    if (channels[c].type == Imf::UINT) {
      integers[c].resize(pixels);
      char* ibase = reinterpret_cast<char*>(integers[c].data()) -
                    (ptrdiff_t(window.min.x) + ptrdiff_t(window.min.y) * width) * ptrdiff_t(sizeof(uint32_t));
      fb.insert(channels[c].name, Imf::Slice(Imf::UINT, ibase, sizeof(uint32_t), size_t(width) * sizeof(uint32_t)));
    } else {
      fb.insert(channels[c].name, Imf::Slice(Imf::FLOAT, base + c * sizeof(float), nc * sizeof(float),
                                             size_t(width) * nc * sizeof(float)));
    }
  }
  try {
    file->setFrameBuffer(fb);
    file->readPixels(window.min.y, window.max.y);
  } catch (const std::exception& e) {
    return decodeFailure(e.what());
  }
  const double scale = 1.0 / 4294967295.0;
  for (size_t c = 0; c < nc; ++c)
    for (size_t i = 0; i < integers[c].size(); ++i) r.image.pixels[i * nc + c] = float(integers[c][i] * scale);
  return r;
}

}  // namespace tessera::decode
