// tessera-validate decodes images with decoders of its own (worker/render/
// decode/), the worker with OpenImageIO: the server's validator must accept
// exactly the images a worker accepts, at the same sizes, with the same bits
// (a probe's brightest texel and luminance integrals come from them). Every
// test image goes through both readers: the generated layouts with their
// truncated and corrupted copies (tests/images/make_parity_images.py), the
// bundled probes, ../shared/data's textures (files and those inside .glb
// files) and probes, and the probe fuzzer's seeds and regressions.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "render/builtin_image_reader.h"
#include "render/image_magic.h"
#include "render/image_reader_module.h"

namespace fs = std::filesystem;
using namespace tessera;

namespace {

std::vector<unsigned char> readBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {});
}

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

struct Sample {
  std::string name;
  std::vector<unsigned char> bytes;
};

bool isImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = char(std::tolower((unsigned char)c));
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".hdr" || ext == ".pfm" || ext == ".exr";
}

// The images in a .glb's binary chunk (bufferView images), as the loader hands them over.
void glbImages(const fs::path& p, std::vector<Sample>& out) {
  const std::vector<unsigned char> b = readBytes(p);
  auto le32 = [&](size_t at) { return uint32_t(b[at]) | uint32_t(b[at + 1]) << 8 | uint32_t(b[at + 2]) << 16 | uint32_t(b[at + 3]) << 24; };
  if (b.size() < 28 || std::memcmp(b.data(), "glTF", 4) != 0) return;
  const uint32_t jsonLength = le32(12);
  const nlohmann::json doc = nlohmann::json::parse(b.begin() + 20, b.begin() + 20 + jsonLength);
  const size_t bin = 20 + ((jsonLength + 3) & ~3u) + 8;
  if (!doc.contains("images")) return;
  for (size_t i = 0; i < doc["images"].size(); ++i) {
    const auto& image = doc["images"][i];
    if (!image.contains("bufferView")) continue;
    const auto& view = doc["bufferViews"][image["bufferView"].get<size_t>()];
    const size_t offset = bin + view.value("byteOffset", size_t(0)), length = view["byteLength"].get<size_t>();
    out.push_back({p.string() + " image " + std::to_string(i),
                   std::vector<unsigned char>(b.begin() + offset, b.begin() + offset + length)});
  }
}

std::vector<Sample> corpus() {
  std::vector<Sample> all;
  auto walk = [&](const fs::path& dir, bool everyFile) {
    if (dir.empty() || !fs::is_directory(dir)) return;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      if (!e.is_regular_file()) continue;
      if (e.path().extension() == ".glb") glbImages(e.path(), all);
      else if (everyFile || isImageFile(e.path())) all.push_back({e.path().string(), readBytes(e.path())});
    }
  };
  walk(env("TESSERA_PARITY_IMAGES_DIR"), true);
  walk(env("TESSERA_SCENES_DIR"), false);
  walk(env("TESSERA_SHARED_DATA"), false);
  const fs::path fuzz = fs::path(env("TESSERA_SOURCE_DIR")) / "tests" / "fuzz";
  walk(fuzz / "corpus" / "fuzz_probe_reader", true);
  walk(fuzz / "regressions" / "fuzz_probe_reader", true);
  return all;
}

// The extension the service would hand OpenImageIO (the stored probe's, a texture's mime type).
std::string nameHint(const std::vector<unsigned char>& b) {
  switch (imageFormatByMagic(b.data(), b.size())) {
    case ImageFormat::Png: return "image.png";
    case ImageFormat::Jpeg: return "image.jpg";
    case ImageFormat::Radiance: return "probe.hdr";
    case ImageFormat::Pfm: return "probe.pfm";
    case ImageFormat::OpenExr: return "probe.exr";
    default: return "image.png";
  }
}

}  // namespace

TEST(ImageReaderParity, EveryTestImageDecodesToTheSameBitsOrIsRefusedByBoth) {
  const std::vector<Sample> samples = corpus();
  ASSERT_GT(samples.size(), 200u) << "the generated images are missing (TESSERA_PARITY_IMAGES_DIR)";
  const ImageReaderModule& oiio = imageReaderModule();  // the worker's: OpenImageIO, loaded from BUILD/lib
  const ImageReaderModule& own = builtinImageReader();
  size_t decoded = 0, refused = 0;
  for (const Sample& s : samples) {
    SCOPED_TRACE(s.name);
    const ImageReadResult a = oiio.readMemory(s.bytes, nameHint(s.bytes));
    const ImageReadResult b = own.readMemory(s.bytes, nameHint(s.bytes));
    ASSERT_EQ(a.error.empty(), b.error.empty()) << "OpenImageIO: " << (a.error.empty() ? "decoded" : a.error)
                                                << "; tessera-validate: " << (b.error.empty() ? "decoded" : b.error);
    if (!a.error.empty()) {
      ++refused;
      continue;
    }
    ++decoded;
    ASSERT_EQ(a.image.width, b.image.width);
    ASSERT_EQ(a.image.height, b.image.height);
    ASSERT_EQ(a.image.channels, b.image.channels);
    ASSERT_EQ(a.image.pixels.size(), b.image.pixels.size());
    for (size_t i = 0; i < a.image.pixels.size(); ++i)
      if (std::memcmp(&a.image.pixels[i], &b.image.pixels[i], sizeof(float)) != 0)
        FAIL() << "sample " << i << " (channel " << i % size_t(a.image.channels) << "): OpenImageIO "
               << a.image.pixels[i] << ", tessera-validate " << b.image.pixels[i];
  }
  EXPECT_GT(decoded, 50u);
  EXPECT_GT(refused, 10u);
  std::printf("%zu images decoded to the same bits, %zu refused by both\n", decoded, refused);
}

// Through a file as well: the probe path reads the stored file, not memory.
TEST(ImageReaderParity, FilesReadAsMemoryDoes) {
  const fs::path dir = env("TESSERA_SCENES_DIR");
  for (const char* name : {"sky.hdr", "sky.pfm"}) {
    const std::string path = (dir / name).string();
    const ImageReadResult a = imageReaderModule().readFile(path), b = builtinImageReader().readFile(path);
    ASSERT_TRUE(a.error.empty() && b.error.empty()) << a.error << b.error;
    ASSERT_EQ(a.image.pixels.size(), b.image.pixels.size());
    EXPECT_EQ(0, std::memcmp(a.image.pixels.data(), b.image.pixels.data(), a.image.pixels.size() * sizeof(float)));
  }
}
