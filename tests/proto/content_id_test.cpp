// The server names uploads it streamed to disk by contentIdOfFiles, and
// farm workers check what they download with contentId over bytes: the two
// must agree, or every farm download of a streamed upload fails its check.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "content_id.h"
#include "sha256.h"

namespace tessera {
namespace {

std::string writeTemp(const std::string& name, const std::string& bytes) {
  const char* tmp = std::getenv("TESSERA_TEST_TMP");
  const std::string dir = std::string(tmp ? tmp : "/tmp") + "/content_id";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + name;
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  out.close();
  EXPECT_TRUE(out) << "cannot write " << path;
  return path;
}

std::string pattern(size_t n, unsigned seed) {
  std::string s(n, '\0');
  for (size_t i = 0; i < n; ++i) s[i] = char((i * 2654435761u + seed) >> 13);
  return s;
}

TEST(ContentId, FilesOnDiskGetTheIdOfTheirBytes) {
  // Larger than the 1 MiB read buffer, so the reads are split.
  const std::string one = pattern((1 << 20) * 2 + 17, 1);
  EXPECT_EQ(contentIdOfFiles({{"probe", writeTemp("one", one)}}), sha256Hex(one));
  EXPECT_EQ(contentIdOfFiles({{"probe", writeTemp("one", one)}}), contentId({{"probe", one}}));
}

TEST(ContentId, MultiFileIdsAgreeWhateverTheOrder) {
  const std::string gltf = "{\"asset\":{\"version\":\"2.0\"}}", bin = pattern(3 << 19, 2), png = pattern(100, 3);
  const std::string fromBytes = contentId({{"scene.gltf", gltf}, {"buffer.bin", bin}, {"tex.png", png}});
  EXPECT_EQ(contentIdOfFiles({{"tex.png", writeTemp("tex", png)},
                              {"scene.gltf", writeTemp("gltf", gltf)},
                              {"buffer.bin", writeTemp("bin", bin)}}),
            fromBytes);
  // Names and sizes are part of the id: a renamed file is another asset.
  EXPECT_NE(contentId({{"scene.gltf", gltf}, {"buffer2.bin", bin}, {"tex.png", png}}), fromBytes);
}

TEST(ContentId, AMissingFileThrows) {
  EXPECT_THROW(contentIdOfFiles({{"a", "/nonexistent/tessera/a"}}), std::runtime_error);
}

}  // namespace
}  // namespace tessera
