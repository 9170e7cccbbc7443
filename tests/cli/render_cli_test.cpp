// Black-box tests of `tessera-worker render` (CONTRACT "Binaries"): the real
// binary is run as a child process, its stderr and exit status captured.
//   success: exit 0, the image exists and reads back with the right size;
//   bad input: exit 2 and exactly one line on stderr naming the file and the problem.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "render/image_io.h"

namespace fs = std::filesystem;

namespace {

std::string envOr(const char* name, const std::string& fallback = "") {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

std::string workerBinary() { return envOr("TESSERA_BIN_DIR", "bin") + "/tessera-worker"; }
std::string scenesDir() { return envOr("TESSERA_SCENES_DIR", "scenes"); }
std::string scene(const std::string& name) { return scenesDir() + "/" + name; }

struct RunResult {
  int exitCode = -1;    // the exit status, or 128 + signal
  bool signaled = false;
  std::string out, err;
};

// fork + execv with stdout and stderr captured through pipes (read with poll,
// so neither pipe can fill up and block the child).
RunResult runWorker(const std::vector<std::string>& args, rlim_t addressSpaceLimit = RLIM_INFINITY) {
  std::vector<std::string> argvStrings = {workerBinary()};
  argvStrings.insert(argvStrings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : argvStrings) argv.push_back(s.data());
  argv.push_back(nullptr);

  int outPipe[2], errPipe[2];
  if (pipe(outPipe) != 0 || pipe(errPipe) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    dup2(outPipe[1], 1);
    dup2(errPipe[1], 2);
    close(outPipe[0]);
    close(outPipe[1]);
    close(errPipe[0]);
    close(errPipe[1]);
    const int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, 0);
    if (addressSpaceLimit != RLIM_INFINITY) {
      const rlimit limit{addressSpaceLimit, addressSpaceLimit};
      setrlimit(RLIMIT_AS, &limit);
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(outPipe[1]);
  close(errPipe[1]);
  RunResult r;
  pollfd fds[2] = {{outPipe[0], POLLIN, 0}, {errPipe[0], POLLIN, 0}};
  std::string* sinks[2] = {&r.out, &r.err};
  int open = 2;
  char buf[4096];
  while (open > 0) {
    if (poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = read(fds[k].fd, buf, sizeof buf);
      if (n > 0) {
        sinks[k]->append(buf, size_t(n));
      } else {
        close(fds[k].fd);
        fds[k].fd = -1;
        --open;
      }
    }
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) {
    r.exitCode = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    r.signaled = true;
    r.exitCode = 128 + WTERMSIG(status);
  }
  return r;
}

size_t countChar(const std::string& s, char c) { return size_t(std::count(s.begin(), s.end(), c)); }

// A fresh scratch folder per test (ctest may run tests in parallel).
fs::path scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path dir = fs::path(envOr("TESSERA_TEST_TMP", fs::temp_directory_path().string())) / "cli" /
                 (std::string(info->test_suite_name()) + "." + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void writeBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
  ASSERT_TRUE(f.good()) << p;
}

std::string readBytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// Little-endian PFM, rows bottom first; `rgb` is given top row first.
std::string pfm(int w, int h, const std::vector<float>& rgbTopFirst) {
  std::string s = "PF\n" + std::to_string(w) + " " + std::to_string(h) + "\n-1.0\n";
  for (int y = h - 1; y >= 0; --y)
    s.append(reinterpret_cast<const char*>(&rgbTopFirst[size_t(y) * w * 3]), size_t(w) * 3 * sizeof(float));
  return s;
}

// Asserts the contract for bad input: exit 2, exactly one line on stderr,
// which names `file` and contains each of `problemWords` (case-insensitive).
void expectBadInput(const std::vector<std::string>& args, const std::string& file,
                    const std::vector<std::string>& problemWords, rlim_t addressSpaceLimit = RLIM_INFINITY) {
  const RunResult r = runWorker(args, addressSpaceLimit);
  std::string cmd;
  for (const auto& a : args) cmd += " " + a;
  SCOPED_TRACE("tessera-worker" + cmd);
  EXPECT_FALSE(r.signaled) << "crashed with signal " << (r.exitCode - 128) << "; stderr: " << r.err;
  EXPECT_EQ(r.exitCode, 2) << "stderr: " << r.err;
  EXPECT_EQ(countChar(r.err, '\n'), 1u) << "stderr must be exactly one line, got:\n" << r.err;
  EXPECT_TRUE(!r.err.empty() && r.err.back() == '\n') << "stderr: " << r.err;
  EXPECT_EQ(countChar(r.err, '\r'), 0u) << "no progress output before an error: " << r.err;
  EXPECT_NE(r.err.find(file), std::string::npos) << "stderr does not name '" << file << "': " << r.err;
  std::string lower = r.err;
  for (char& c : lower) c = char(std::tolower((unsigned char)c));
  for (const std::string& w : problemWords) {
    std::string lw = w;
    for (char& c : lw) c = char(std::tolower((unsigned char)c));
    EXPECT_NE(lower.find(lw), std::string::npos) << "stderr does not mention '" << w << "': " << r.err;
  }
  EXPECT_TRUE(r.out.empty()) << "stdout: " << r.out;
}

std::vector<std::string> smallRender(const std::string& scenePath, const std::string& out) {
  return {"render", scenePath, "--width", "32", "--height", "32", "--spp", "4", "--quiet", "-o", out};
}

void expectRenderOk(const std::vector<std::string>& args) {
  const RunResult r = runWorker(args);
  std::string cmd;
  for (const auto& a : args) cmd += " " + a;
  ASSERT_EQ(r.exitCode, 0) << "tessera-worker" << cmd << "\nstderr: " << r.err;
}

void expectImage(const fs::path& p, int w, int h, int channels, bool wantNonBlack = true) {
  ASSERT_TRUE(fs::is_regular_file(p)) << p;
  const tessera::FloatImage img = tessera::readImageFile(p.string());
  EXPECT_EQ(img.width, w) << p;
  EXPECT_EQ(img.height, h) << p;
  EXPECT_EQ(img.channels, channels) << p;
  size_t nonFinite = 0, negative = 0;
  double sum = 0.0;
  for (float v : img.pixels) {
    if (!std::isfinite(v)) ++nonFinite;
    else if (v < 0.0f) ++negative;
    else sum += v;
  }
  EXPECT_EQ(nonFinite, 0u) << p;
  EXPECT_EQ(negative, 0u) << p;
  if (wantNonBlack) {
    EXPECT_GT(sum, 0.0) << p << " is black";
  }
}

std::vector<std::string> exrChannelNames(const fs::path& p) {
  auto in = OIIO::ImageInput::open(p.string());
  if (!in) return {};
  return in->spec().channelnames;
}

}  // namespace

// ---------------------------------------------------------------- success

TEST(RenderCli, CornellToExrAndPng) {
  const fs::path dir = scratch();
  expectRenderOk(smallRender(scene("cornell.glb"), (dir / "cornell.exr").string()));
  expectImage(dir / "cornell.exr", 32, 32, 3);
  expectRenderOk(smallRender(scene("cornell.glb"), (dir / "cornell.png").string()));
  expectImage(dir / "cornell.png", 32, 32, 3);
  // The .gltf (data-URI buffer) renders the same way.
  expectRenderOk(smallRender(scene("cornell.gltf"), (dir / "cornell_gltf.exr").string()));
  expectImage(dir / "cornell_gltf.exr", 32, 32, 3);
}

TEST(RenderCli, NonSquareSizeAndProgressOutput) {
  const fs::path dir = scratch();
  const fs::path out = dir / "wide.exr";
  const RunResult r = runWorker({"render", scene("cornell.glb"), "--width", "40", "--height", "24", "--spp", "2",
                                 "-o", out.string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  expectImage(out, 40, 24, 3);
  // Without --quiet the summary names the output file.
  EXPECT_NE(r.err.find(out.string()), std::string::npos) << r.err;
}

TEST(RenderCli, ProbeSceneWithHdrAndPfm) {
  const fs::path dir = scratch();
  for (const std::string probe : {"sky.hdr", "sky.pfm"})
    for (const std::string ext : {".exr", ".png"}) {
      const fs::path out = dir / ("probe_" + probe.substr(4) + ext);
      std::vector<std::string> args = smallRender(scene("probe_scene.glb"), out.string());
      args.insert(args.end(), {"--probe", scene(probe)});
      expectRenderOk(args);
      expectImage(out, 32, 32, 3);
    }
  // The same probe as .hdr (RGBE, 8-bit mantissa) and .pfm (float) lights the
  // scene nearly the same.
  const auto a = tessera::readImageFile((dir / "probe_hdr.exr").string());
  const auto b = tessera::readImageFile((dir / "probe_pfm.exr").string());
  double sa = 0, sb = 0;
  for (float v : a.pixels) sa += v;
  for (float v : b.pixels) sb += v;
  EXPECT_NEAR(sa / sb, 1.0, 0.05);
}

TEST(RenderCli, ProbeOptionsAreAccepted) {
  const fs::path dir = scratch();
  const fs::path out = dir / "rotated.exr";
  std::vector<std::string> args = smallRender(scene("probe_scene.glb"), out.string());
  args.insert(args.end(), {"--probe", scene("sky.pfm"), "--probe-mapping", "latlong", "--probe-rotation", "90",
                           "--probe-intensity", "0.5", "--strategy", "bsdf", "--seed", "7"});
  expectRenderOk(args);
  expectImage(out, 32, 32, 3);
}

// KHR_lights_punctual's candela and lux are read at 683 lm/W unless the file
// says watts: the same delta-lit scene is exactly 683 times brighter then.
TEST(RenderCli, LightUnitsScaleThePunctualLights) {
  const fs::path dir = scratch();
  const fs::path photometric = dir / "photometric.exr", watts = dir / "watts.exr";
  std::vector<std::string> args = smallRender(scene("suite/punctual.gltf"), photometric.string());
  args.insert(args.end(), {"--strategy", "light", "--max-depth", "1"});
  expectRenderOk(args);
  args[args.size() - 5] = watts.string();  // -o's value, before the four options added above
  args.insert(args.end(), {"--light-units", "watts"});
  expectRenderOk(args);
  const tessera::FloatImage a = tessera::readImageFile(photometric.string()), b = tessera::readImageFile(watts.string());
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  double sa = 0.0, sb = 0.0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    sa += a.pixels[i];
    sb += b.pixels[i];
  }
  ASSERT_GT(sa, 0.0);
  EXPECT_NEAR(sb / sa, 683.0, 683.0 * 1e-4);
  expectBadInput({"render", scene("cornell.glb"), "--light-units", "lumens", "-o", (dir / "x.exr").string()},
                 "command line", {"--light-units", "photometric or watts"});
}

TEST(RenderCli, MisCompensationChangesOnlyMis) {
  // On (the default): MIS samples the probe's excess over its mean (another
  // image of the same scene); the light strategy keeps its bits.
  const fs::path dir = scratch();
  auto render = [&](const std::string& name, std::vector<std::string> extra) {
    const fs::path out = dir / (name + ".exr");
    std::vector<std::string> args = smallRender(scene("probe_scene.glb"), out.string());
    args.insert(args.end(), {"--probe", scene("sky.hdr"), "--seed", "3"});
    args.insert(args.end(), extra.begin(), extra.end());
    expectRenderOk(args);
    return tessera::readImageFile(out.string()).pixels;
  };
  const auto mis = render("mis", {}), misOff = render("mis_off", {"--mis-compensation", "off"}),
             misOn = render("mis_on", {"--mis-compensation", "on"});
  EXPECT_EQ(mis, misOn);
  EXPECT_NE(mis, misOff);
  EXPECT_EQ(render("light", {"--strategy", "light"}),
            render("light_on", {"--strategy", "light", "--mis-compensation", "on"}));
}

TEST(RenderCli, VarianceAddsChannels) {
  const fs::path dir = scratch();
  const fs::path plain = dir / "plain.exr", withVar = dir / "variance.exr";
  expectRenderOk(smallRender(scene("cornell.glb"), plain.string()));
  std::vector<std::string> args = smallRender(scene("cornell.glb"), withVar.string());
  args.push_back("--variance");
  expectRenderOk(args);
  expectImage(plain, 32, 32, 3);
  const tessera::FloatImage p = tessera::readImageFile(plain.string());
  const tessera::FloatImage v = tessera::readImageFile(withVar.string());
  ASSERT_EQ(v.width, 32);
  ASSERT_EQ(v.height, 32);
  ASSERT_GT(v.channels, 3) << "--variance adds no channels";
  EXPECT_EQ(v.channels, 7);
  const std::vector<std::string> names = exrChannelNames(withVar);
  for (const char* want : {"R", "G", "B", "variance.R", "variance.G", "variance.B", "samples"})
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << "missing channel " << want;
  // The RGB mean is the same with or without the extra layers, the variance is
  // finite and >= 0, and every pixel has its 4 samples.
  const int iR = int(std::find(names.begin(), names.end(), "R") - names.begin());
  const int iVar = int(std::find(names.begin(), names.end(), "variance.R") - names.begin());
  const int iN = int(std::find(names.begin(), names.end(), "samples") - names.begin());
  ASSERT_LT(iN, v.channels);
  size_t mismatches = 0, badVariance = 0, badCount = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      for (int k = 0; k < 3; ++k) {
        if (p.at(x, y, k) != v.at(x, y, iR + k)) ++mismatches;
        const float var = v.at(x, y, iVar + k);
        if (!std::isfinite(var) || var < 0.0f) ++badVariance;
      }
      if (v.at(x, y, iN) != 4.0f) ++badCount;
    }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(badVariance, 0u);
  EXPECT_EQ(badCount, 0u);
}

// ---------------------------------------------------------------- bad scene files

TEST(RenderCli, TheReportNamesTheEmbreeKernels) {
  const fs::path dir = scratch();
  unsetenv("TESSERA_EMBREE_ISA");
  std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
  args.erase(std::find(args.begin(), args.end(), "--quiet"));
  const RunResult r = runWorker(args);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  __builtin_cpu_init();
  // x86-64-v3: what Embree's AVX2 kernels need.
  const std::string expected = __builtin_cpu_supports("x86-64-v3") ? "Embree avx2 kernels" : "Embree native kernels";
  EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
}

// A TESSERA_EMBREE_ISA the worker cannot honour is this machine's
// configuration, not the user's scene: exit 3, one line, no image.
TEST(RenderCli, UnknownEmbreeIsaExits3) {
  const fs::path dir = scratch();
  setenv("TESSERA_EMBREE_ISA", "avx1024", 1);
  const RunResult r = runWorker(smallRender(scene("cornell.glb"), (dir / "out.exr").string()));
  unsetenv("TESSERA_EMBREE_ISA");
  EXPECT_EQ(r.exitCode, 3) << r.err;
  EXPECT_EQ(countChar(r.err, '\n'), 1u) << r.err;
  EXPECT_NE(r.err.find("configuration error: TESSERA_EMBREE_ISA=avx1024"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.exr"));
}

TEST(RenderCli, MissingSceneFile) {
  const fs::path dir = scratch();
  const std::string missing = (dir / "no_such_scene.glb").string();
  expectBadInput(smallRender(missing, (dir / "out.exr").string()), missing, {});
  EXPECT_FALSE(fs::exists(dir / "out.exr"));
}

TEST(RenderCli, ADirectoryIsNotAScene) {
  const fs::path dir = scratch();
  expectBadInput(smallRender(dir.string(), (dir / "out.exr").string()), dir.string(), {"directory"});
}

// A zero-scale camera node used to give NaN camera rays, and Embree aborted
// the process on them: now the camera is skipped with a warning.
TEST(RenderCli, ZeroScaleCameraIsSkippedNotACrash) {
  const fs::path dir = scratch();
  std::string text = readBytes(scene("cornell.gltf"));
  const std::string key = "\"camera\": 0,";
  const size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos) << "cornell.gltf has no camera node";
  text.insert(at + key.size(), " \"scale\": [0, 0, 0],");
  const fs::path p = dir / "zero_scale_camera.gltf";
  writeBytes(p, text);
  std::vector<std::string> args = smallRender(p.string(), (dir / "out.exr").string());
  args.erase(std::find(args.begin(), args.end(), "--quiet"));
  const RunResult r = runWorker(args);
  EXPECT_FALSE(r.signaled) << r.err;
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("camera"), std::string::npos) << r.err;
  expectImage(dir / "out.exr", 32, 32, 3);
}

// Coordinates that are finite as doubles but whose difference overflows a
// float gave NaN rays too; the CLI bounds them like the job API (+-1e12).
TEST(RenderCli, CameraOverrideBeyondTheBoundIsRefused) {
  const fs::path dir = scratch();
  for (const char* position : {"1e39,0,0", "3e38,0,0", "1e13,0,0"}) {
    std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
    args.insert(args.end(), {"--camera-position", position, "--camera-look-at", "-3e38,0,0"});
    expectBadInput(args, "command line", {"--camera-position", "1e12"});
  }
  EXPECT_FALSE(fs::exists(dir / "out.exr"));
}

TEST(RenderCli, TargetErrorFlagsOutOfRangeAreRefused) {
  const fs::path dir = scratch();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--target-error", "0"}, "--target-error"},
      {{"--target-error", "2"}, "--target-error"},
      {{"--target-error", "1e-3", "--mis-allocation", "adaptive"}, "--mis-allocation adaptive"},
      {{"--target-error", "1e-3", "--tile", "20"}, "multiple of 8"},
      {{"--time-limit", "0"}, "--time-limit"},
      {{"--time-limit", "1e9"}, "--time-limit"},
      {{"--samples-map", (dir / "map.jpg").string()}, ".png"},
  };
  for (const auto& [flags, says] : cases) {
    std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
    args.insert(args.end(), flags.begin(), flags.end());
    expectBadInput(args, flags[0] == "--samples-map" ? (dir / "map.jpg").string() : "command line", {says});
  }
  EXPECT_FALSE(fs::exists(dir / "out.exr"));
}

// An image whose film cannot fit is refused at once, with the size it needs,
// instead of failing (or being killed) after the render. The limit here is
// the process's address space, set for the child: 1 GiB against the ~24 GiB
// a 16384 x 16384 film needs.
TEST(RenderCli, AnImageTooLargeForMemoryIsRefusedBeforeRendering) {
  const fs::path dir = scratch();
  expectBadInput({"render", scene("cornell.glb"), "--width", "16384", "--height", "16384", "--spp", "1", "-o",
                  (dir / "out.exr").string()},
                 "command line", {"16384x16384", "GiB"}, rlim_t(1) << 30);
  EXPECT_FALSE(fs::exists(dir / "out.exr"));
}

TEST(RenderCli, EmptySceneFile) {
  const fs::path dir = scratch();
  for (const std::string name : {"empty.glb", "empty.gltf"}) {
    const fs::path p = dir / name;
    writeBytes(p, "");
    expectBadInput(smallRender(p.string(), (dir / "out.exr").string()), p.string(), {"empty"});
  }
  EXPECT_FALSE(fs::exists(dir / "out.exr"));
}

TEST(RenderCli, TruncatedGlb) {
  const fs::path dir = scratch();
  const std::string whole = readBytes(scene("cornell.glb"));
  ASSERT_GT(whole.size(), 1000u);
  // Inside the header, inside the JSON chunk header, inside the JSON, inside
  // the BIN chunk, and just short of the end.
  const std::vector<size_t> lengths = {1, 11, 12, 20, 100, whole.size() / 2, whole.size() - 100,
                                       whole.size() - 4, whole.size() - 1};
  for (size_t n : lengths) {
    const fs::path p = dir / ("cut_" + std::to_string(n) + ".glb");
    writeBytes(p, whole.substr(0, n));
    expectBadInput(smallRender(p.string(), (dir / "out.exr").string()), p.string(), {});
  }
  EXPECT_FALSE(fs::exists(dir / "out.exr"));
}

TEST(RenderCli, RandomBytesGlb) {
  const fs::path dir = scratch();
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 4; ++trial) {
    std::string bytes(3000, '\0');
    for (char& c : bytes) c = char(rng() & 0xff);
    if (trial >= 2) {
      // A valid-looking GLB header in front of the noise.
      const uint32_t header[3] = {0x46546c67u /* "glTF" */, 2u, uint32_t(bytes.size())};
      std::memcpy(bytes.data(), header, sizeof header);
    }
    const fs::path p = dir / ("random_" + std::to_string(trial) + ".glb");
    writeBytes(p, bytes);
    expectBadInput(smallRender(p.string(), (dir / "out.exr").string()), p.string(), {});
  }
}

TEST(RenderCli, CorruptJsonGltf) {
  const fs::path dir = scratch();
  const std::string text = readBytes(scene("cornell.gltf"));
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"cut.gltf", text.substr(0, text.size() / 2)},
      {"garbage.gltf", "this is not json\nat all\n"},
      {"array.gltf", "[1, 2, 3]"},
      {"noasset.gltf", "{\"scenes\": [], \"nodes\": [}"},
  };
  for (const auto& [name, body] : cases) {
    const fs::path p = dir / name;
    writeBytes(p, body);
    expectBadInput(smallRender(p.string(), (dir / "out.exr").string()), p.string(), {});
  }
}

namespace {

// cornell.gltf with its data-URI buffer replaced by `uri`.
std::string cornellWithBufferUri(const std::string& uri) {
  std::string text = readBytes(scene("cornell.gltf"));
  const std::string key = "data:application/octet-stream;base64,";
  const size_t start = text.find(key);
  if (start == std::string::npos) return {};
  const size_t end = text.find('"', start);
  return text.substr(0, start) + uri + text.substr(end);
}

}  // namespace

TEST(RenderCli, GltfWithMissingBufferFile) {
  const fs::path dir = scratch();
  const fs::path p = dir / "missing_buffer.gltf";
  const std::string body = cornellWithBufferUri("cornell_data.bin");
  ASSERT_FALSE(body.empty());
  writeBytes(p, body);
  expectBadInput(smallRender(p.string(), (dir / "out.exr").string()), p.string(), {"cornell_data.bin"});
}

TEST(RenderCli, GltfBufferOutsideItsFolder) {
  const fs::path dir = scratch();
  fs::create_directories(dir / "scene");
  // A real file next to the scene's folder, so "not found" cannot be the reason.
  writeBytes(dir / "secret.bin", std::string(4096, 'x'));
  const std::vector<std::string> uris = {"../../etc/passwd", "/etc/passwd", "file:///etc/passwd", "../secret.bin",
                                         (dir / "secret.bin").string(), "sub/../../secret.bin",
                                         "%2e%2e/secret.bin"};
  int i = 0;
  for (const std::string& uri : uris) {
    const fs::path p = dir / "scene" / ("outside_" + std::to_string(i++) + ".gltf");
    const std::string body = cornellWithBufferUri(uri);
    ASSERT_FALSE(body.empty());
    writeBytes(p, body);
    SCOPED_TRACE("uri " + uri);
    const RunResult r = runWorker(smallRender(p.string(), (dir / "out.exr").string()));
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(countChar(r.err, '\n'), 1u) << r.err;
    EXPECT_NE(r.err.find(p.string()), std::string::npos) << r.err;
    // The message says why: outside the folder / not allowed, not merely "not found".
    EXPECT_TRUE(r.err.find("outside") != std::string::npos || r.err.find("not allowed") != std::string::npos)
        << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "out.exr"));
}

TEST(RenderCli, GltfWithExternalBufferInsideItsFolderRenders) {
  // The positive counterpart of the sandbox: a .bin next to the .gltf is fine.
  const fs::path dir = scratch();
  std::string text = readBytes(scene("cornell.gltf"));
  const std::string key = "data:application/octet-stream;base64,";
  const size_t start = text.find(key);
  ASSERT_NE(start, std::string::npos);
  const size_t end = text.find('"', start);
  const std::string b64 = text.substr(start + key.size(), end - start - key.size());
  // Decode base64 (the standard alphabet, with padding).
  std::string bin;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : b64) {
    int v;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    else if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    else if (c >= '0' && c <= '9') v = c - '0' + 52;
    else if (c == '+') v = 62;
    else if (c == '/') v = 63;
    else continue;
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bin.push_back(char((acc >> bits) & 0xff));
    }
  }
  fs::create_directories(dir / "scene" / "data");
  writeBytes(dir / "scene" / "data" / "cornell.bin", bin);
  const fs::path p = dir / "scene" / "external.gltf";
  writeBytes(p, text.substr(0, start) + "data/cornell.bin" + text.substr(end));
  expectRenderOk(smallRender(p.string(), (dir / "out.exr").string()));
  expectImage(dir / "out.exr", 32, 32, 3);
}

// ---------------------------------------------------------------- bad probes

TEST(RenderCli, ProbeThatIsNotAnImage) {
  const fs::path dir = scratch();
  for (const std::string name : {"text.hdr", "text.exr", "text.pfm"}) {
    const fs::path p = dir / name;
    writeBytes(p, "hello, I am not an image\n");
    std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
    args.insert(args.end(), {"--probe", p.string()});
    expectBadInput(args, p.string(), {});
  }
  const std::string missing = (dir / "no_such_probe.hdr").string();
  std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
  args.insert(args.end(), {"--probe", missing});
  expectBadInput(args, missing, {});
  EXPECT_FALSE(fs::exists(dir / "out.exr"));
}

TEST(RenderCli, TruncatedHdr) {
  const fs::path dir = scratch();
  const std::string whole = readBytes(scene("sky.hdr"));
  ASSERT_GT(whole.size(), 10000u);
  for (size_t n : {size_t(20), size_t(60), whole.size() / 2, whole.size() - 3}) {
    const fs::path p = dir / ("cut_" + std::to_string(n) + ".hdr");
    writeBytes(p, whole.substr(0, n));
    std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
    args.insert(args.end(), {"--probe", p.string()});
    expectBadInput(args, p.string(), {});
  }
}

TEST(RenderCli, ProbeWithNaNTexel) {
  const fs::path dir = scratch();
  std::vector<float> px(8 * 4 * 3, 0.5f);
  px[(1 * 8 + 5) * 3 + 1] = std::numeric_limits<float>::quiet_NaN();
  const fs::path p = dir / "nan.pfm";
  writeBytes(p, pfm(8, 4, px));
  std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
  args.insert(args.end(), {"--probe", p.string()});
  expectBadInput(args, p.string(), {"finite"});

  px[(1 * 8 + 5) * 3 + 1] = std::numeric_limits<float>::infinity();
  const fs::path q = dir / "inf.pfm";
  writeBytes(q, pfm(8, 4, px));
  args.back() = q.string();
  expectBadInput(args, q.string(), {"finite"});
}

TEST(RenderCli, ProbeWithNegativeTexel) {
  const fs::path dir = scratch();
  std::vector<float> px(8 * 4 * 3, 0.5f);
  px[(3 * 8 + 0) * 3 + 2] = -0.25f;
  const fs::path p = dir / "negative.pfm";
  writeBytes(p, pfm(8, 4, px));
  std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
  args.insert(args.end(), {"--probe", p.string()});
  expectBadInput(args, p.string(), {"negative"});
}

TEST(RenderCli, ProbeWithBadAspectRatio) {
  const fs::path dir = scratch();
  const fs::path p = dir / "wide.pfm";
  writeBytes(p, pfm(6, 2, std::vector<float>(6 * 2 * 3, 1.0f)));
  std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
  args.insert(args.end(), {"--probe", p.string()});
  expectBadInput(args, p.string(), {"6x2"});
  // A named mapping that the image does not fit.
  const fs::path sq = dir / "square.pfm";
  writeBytes(sq, pfm(4, 4, std::vector<float>(4 * 4 * 3, 1.0f)));
  args.back() = sq.string();
  args.insert(args.end(), {"--probe-mapping", "latlong"});
  expectBadInput(args, sq.string(), {"2:1"});
}

// ---------------------------------------------------------------- bad options

TEST(RenderCli, UnknownStrategy) {
  const fs::path dir = scratch();
  std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
  args.insert(args.end(), {"--strategy", "photon"});
  expectBadInput(args, "command line", {"--strategy", "photon"});
}

TEST(RenderCli, MisCompensationTakesOnOrOff) {
  const fs::path dir = scratch();
  std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
  args.insert(args.end(), {"--mis-compensation", "yes"});
  expectBadInput(args, "command line", {"--mis-compensation", "yes"});
}

TEST(RenderCli, UnknownTriangleSampling) {
  const fs::path dir = scratch();
  std::vector<std::string> args = smallRender(scene("cornell.glb"), (dir / "out.exr").string());
  args.insert(args.end(), {"--triangle-sampling", "solid-angle"});
  expectBadInput(args, "command line", {"--triangle-sampling", "solid-angle", "area, solid_angle or auto"});
}

TEST(RenderCli, NegativeSpp) {
  const fs::path dir = scratch();
  expectBadInput({"render", scene("cornell.glb"), "--spp", "-1", "-o", (dir / "out.exr").string()}, "command line",
                 {"--spp"});
  expectBadInput({"render", scene("cornell.glb"), "--spp", "0", "-o", (dir / "out.exr").string()}, "command line",
                 {"--spp"});
  expectBadInput({"render", scene("cornell.glb"), "--spp", "four", "-o", (dir / "out.exr").string()},
                 "command line", {"--spp"});
}

TEST(RenderCli, ZeroWidth) {
  const fs::path dir = scratch();
  expectBadInput({"render", scene("cornell.glb"), "--width", "0", "-o", (dir / "out.exr").string()}, "command line",
                 {"--width"});
  expectBadInput({"render", scene("cornell.glb"), "--height", "-5", "-o", (dir / "out.exr").string()},
                 "command line", {"--height"});
  expectBadInput({"render", scene("cornell.glb"), "--width", "99999999999999999999", "-o",
                  (dir / "out.exr").string()},
                 "command line", {"--width"});
}

TEST(RenderCli, UnknownOption) {
  const fs::path dir = scratch();
  expectBadInput({"render", scene("cornell.glb"), "--frobnicate", "-o", (dir / "out.exr").string()}, "command line",
                 {"--frobnicate"});
  // An option that needs a value, given none.
  expectBadInput({"render", scene("cornell.glb"), "-o", (dir / "out.exr").string(), "--spp"}, "command line",
                 {"--spp"});
}

TEST(RenderCli, MissingOutput) {
  expectBadInput({"render", scene("cornell.glb"), "--width", "8"}, "command line", {"-o"});
  // No scene at all.
  expectBadInput({"render", "-o", "x.exr"}, "command line", {"scene"});
}

TEST(RenderCli, BadOutputExtension) {
  const fs::path dir = scratch();
  for (const std::string name : {"out.jpg", "out", "out.exr.txt"}) {
    const std::string out = (dir / name).string();
    expectBadInput({"render", scene("cornell.glb"), "-o", out}, out, {".exr", ".png"});
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST(RenderCli, UnwritableOutput) {
  const fs::path dir = scratch();
  const std::string out = (dir / "no_such_dir" / "out.exr").string();
  expectBadInput({"render", scene("cornell.glb"), "--width", "8", "--height", "8", "--spp", "1", "--quiet", "-o",
                  out},
                 out, {});
}

// Found before the render, not after it: without --quiet, stderr holds the
// error line only (expectBadInput refuses progress output), for a folder that
// does not exist and for an output path that is a folder.
TEST(RenderCli, AnUnwritableOutputIsFoundBeforeRendering) {
  const fs::path dir = scratch();
  fs::create_directories(dir / "taken.png");
  const std::string missingFolder = (dir / "no_such_dir" / "out.png").string(), folder = (dir / "taken.png").string();
  expectBadInput({"render", scene("cornell.glb"), "--width", "8", "--height", "8", "--spp", "1", "-o", missingFolder},
                 missingFolder, {"does not exist"});
  expectBadInput({"render", scene("cornell.glb"), "--width", "8", "--height", "8", "--spp", "1", "-o", folder}, folder,
                 {"directory"});
}

// ---------------------------------------------------------------- determinism

namespace {

std::vector<float> renderPixels(const fs::path& dir, const std::string& name, const std::string& scenePath,
                                std::vector<std::string> extra) {
  const fs::path out = dir / (name + ".exr");
  std::vector<std::string> args = {"render", scenePath, "--width", "48", "--height", "40", "--spp", "4",
                                   "--seed", "3", "--quiet", "-o", out.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  const RunResult r = runWorker(args);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  if (r.exitCode != 0) return {};
  const tessera::FloatImage img = tessera::readImageFile(out.string());
  EXPECT_EQ(img.width, 48);
  EXPECT_EQ(img.height, 40);
  return img.pixels;
}

void expectBitIdentical(const std::vector<float>& a, const std::vector<float>& b, const std::string& what) {
  ASSERT_FALSE(a.empty()) << what;
  ASSERT_EQ(a.size(), b.size()) << what;
  size_t differ = 0, first = a.size();
  for (size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(float)) != 0) {
      if (first == a.size()) first = i;
      ++differ;
    }
  EXPECT_EQ(differ, 0u) << what << ": " << differ << " values differ, the first at index " << first << " ("
                        << (first < a.size() ? a[first] : 0.0f) << " vs " << (first < b.size() ? b[first] : 0.0f)
                        << ")";
}

}  // namespace

TEST(RenderCli, ThreadCountDoesNotChangePixels) {
  const fs::path dir = scratch();
  const auto one = renderPixels(dir, "t1", scene("cornell_glossy.glb"), {"--threads", "1"});
  const auto two = renderPixels(dir, "t2", scene("cornell_glossy.glb"), {"--threads", "2"});
  const auto four = renderPixels(dir, "t4", scene("cornell_glossy.glb"), {"--threads", "4", "--tile", "16"});
  expectBitIdentical(one, two, "--threads 1 vs 2");
  expectBitIdentical(one, four, "--threads 1 vs 4 (tile 16)");
}

TEST(RenderCli, TileSizeDoesNotChangePixels) {
  const fs::path dir = scratch();
  const std::vector<std::string> probe = {"--probe", scene("sky.hdr")};
  auto with = [&](std::vector<std::string> v) {
    v.insert(v.end(), probe.begin(), probe.end());
    return v;
  };
  const auto t8 = renderPixels(dir, "tile8", scene("probe_scene.glb"), with({"--tile", "8"}));
  const auto t64 = renderPixels(dir, "tile64", scene("probe_scene.glb"), with({"--tile", "64"}));
  const auto t7 = renderPixels(dir, "tile7", scene("probe_scene.glb"), with({"--tile", "7", "--threads", "2"}));
  expectBitIdentical(t8, t64, "--tile 8 vs 64");
  expectBitIdentical(t8, t7, "--tile 8 vs 7 (partial tiles, 2 threads)");
}

TEST(RenderCli, SameSeedSameImageDifferentSeedDifferentImage) {
  const fs::path dir = scratch();
  const auto a = renderPixels(dir, "a", scene("cornell.glb"), {});
  const auto b = renderPixels(dir, "b", scene("cornell.glb"), {});
  const auto c = renderPixels(dir, "c", scene("cornell.glb"), {"--seed", "4"});
  expectBitIdentical(a, b, "two runs with the same seed");
  ASSERT_EQ(a.size(), c.size());
  EXPECT_NE(std::memcmp(a.data(), c.data(), a.size() * sizeof(float)), 0) << "--seed has no effect";
}
