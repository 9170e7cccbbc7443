// tessera-bench-probe: what a light probe of a downloadable size costs, to
// load and to keep. It writes a sky with a sun (a Radiance .hdr, flat RGBE,
// as tests/scenes/probe_writer.py does) at 4096x2048 latlong and 2048x2048
// angular, then reads each back as the worker does (Environment::load: the
// OpenImageIO decode, the texel checks, the sampling table) and prints
//   decode:   readImageFile, the file to floats;
//   build:    the Environment from those floats (no copy of them);
//   bytes a texel: Environment::memoryBytes() / texels, all it keeps;
//   peak RSS: the high-water mark during the load, above the RSS before it
//             (/proc/self/clear_refs resets it), in bytes a texel.
// The module load (OpenImageIO's libraries, once per process) is timed
// apart. Each load is repeated; medians are printed.
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "render/environment.h"
#include "render/image_io.h"

namespace {

using namespace tessera;

struct Options {
  std::string dir = "/tmp";
  int latlongWidth = 4096, angularWidth = 2048;
  int repeat = 5;
  int threads = 0;
  bool keep = false;
};

void usage() {
  std::fprintf(stderr,
               "usage: tessera-bench-probe [--dir DIR] [--quick] [--width W] [--angular-width W] [--repeat N]\n"
               "         [--threads N] [--keep]\n"
               "  default: a 4096x2048 latlong and a 2048x2048 angular probe, 5 loads each, written to\n"
               "  DIR (/tmp) and removed after (--keep leaves them); --quick: 3 loads each\n");
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument("missing value after " + a);
      return argv[++i];
    };
    if (a == "--dir") o.dir = value();
    else if (a == "--width") o.latlongWidth = std::stoi(value());
    else if (a == "--angular-width") o.angularWidth = std::stoi(value());
    else if (a == "--repeat") o.repeat = std::max(1, std::stoi(value()));
    else if (a == "--threads") o.threads = std::stoi(value());
    else if (a == "--keep") o.keep = true;
    else if (a == "--quick") o.repeat = 3;
    else if (a == "-h" || a == "--help") {
      usage();
      std::exit(0);
    } else {
      throw std::invalid_argument("unknown option " + a);
    }
  }
  return o;
}

// probe_writer.py's sky_with_sun: blue to white above the horizon, dark
// ground below, a sun of 40000 about 0.6 degrees across.
Color skyWithSun(const vec3& d) {
  const vec3 sun = glm::normalize(vec3(0.4f, 0.6f, -0.69f));
  if (glm::dot(d, sun) > 0.99995f) return Color(40000.0f, 36000.0f, 30000.0f);
  if (d.y > 0.0f) return Color(0.35f + 0.45f * (1.0f - d.y), 0.55f + 0.35f * (1.0f - d.y), 1.0f);
  return Color(0.18f, 0.16f, 0.14f);
}

void writeHdr(const std::string& path, int width, int height, ProbeMapping mapping) {
  std::string out = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y " + std::to_string(height) + " +X " +
                    std::to_string(width) + "\n";
  const size_t header = out.size();
  out.resize(header + size_t(width) * height * 4);
  unsigned char* p = reinterpret_cast<unsigned char*>(&out[header]);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x, p += 4) {
      const std::optional<vec3> d = imageToDirection(mapping, vec2((x + 0.5f) / width, (y + 0.5f) / height));
      const Color c = d ? skyWithSun(*d) : Color(0.0f);
      const float v = maxComponent(c);
      if (v < 1e-32f) {
        p[0] = p[1] = p[2] = p[3] = 0;
        continue;
      }
      int e;
      const float scale = std::frexp(v, &e) * 256.0f / v;
      for (int k = 0; k < 3; ++k) p[k] = (unsigned char)std::min(255.0f, c[k] * scale);
      p[3] = (unsigned char)(e + 128);
    }
  std::ofstream f(path, std::ios::binary);
  f.write(out.data(), std::streamsize(out.size()));
  if (!f) throw std::runtime_error("cannot write " + path);
}

// VmRSS or VmHWM of this process, in bytes.
double procStatus(const char* field) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind(field, 0) == 0) return std::atof(line.c_str() + std::string(field).size()) * 1024.0;
  return 0.0;
}

// Resets VmHWM to the current RSS (Linux >= 4.0); false where it cannot.
bool resetPeakRss() {
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
  return bool(f);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void run(const Options& o, const std::string& name, int width, int height, ProbeMapping mapping) {
  const std::string path = o.dir + "/tessera-bench-probe-" + name + ".hdr";
  writeHdr(path, width, height, mapping);
  const double texels = double(width) * height;
  std::vector<double> decode, build, peak;
  size_t bytes = 0;
  for (int r = 0; r < o.repeat; ++r) {
    const bool peakKnown = resetPeakRss();
    const double rssBefore = procStatus("VmRSS:");
    const auto t0 = std::chrono::steady_clock::now();
    FloatImage image = readImageFile(path);
    const auto t1 = std::chrono::steady_clock::now();
    const Environment env(std::move(image), EnvironmentOptions{}, path);
    const auto t2 = std::chrono::steady_clock::now();
    decode.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    build.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    peak.push_back(peakKnown ? (procStatus("VmHWM:") - rssBefore) / texels : std::nan(""));
    bytes = env.memoryBytes();
  }
  std::printf("%-8s %5dx%-5d %.1f MB .hdr  decode %7.1f ms  build %6.1f ms  load %7.1f ms  keeps %5.2f bytes a texel"
              "  peak RSS +%5.2f bytes a texel\n",
              probeMappingName(mapping), width, height, double(width) * height * 4 / 1e6, median(decode), median(build),
              median(decode) + median(build), double(bytes) / texels, median(peak));
  if (!o.keep) std::remove(path.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
    arena.execute([&] {
      const auto t0 = std::chrono::steady_clock::now();
      loadImageReader();
      const double moduleMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      std::printf("== light probe load (Environment::load), %d threads, median of %d; OpenImageIO module load %.0f ms "
                  "(once a process)\n",
                  arena.max_concurrency(), o.repeat, moduleMs);
      run(o, "latlong", o.latlongWidth, o.latlongWidth / 2, ProbeMapping::LatLong);
      run(o, "angular", o.angularWidth, o.angularWidth, ProbeMapping::Angular);
    });
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tessera-bench-probe: %s\n", e.what());
    usage();
    return 1;
  }
  return 0;
}
