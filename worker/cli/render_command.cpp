#include "render_command.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "arguments.h"
#include "render/embree_device.h"
#include "render/errors.h"
#include "render/gltf_loader.h"
#include "render/image_io.h"
#include "render/render.h"
#include "render/samples_map.h"
#include "render/scene_builder.h"

namespace tessera {

void printRenderUsage() {
  std::fprintf(stderr,
               "usage: tessera-worker render SCENE.(glb|gltf) [--probe FILE] [--width W] [--height H]\n"
               "         [--spp N] [--target-error E] [--time-limit S] [--samples-map OUT.png]\n"
               "         [--strategy mis|bsdf|light] [--mis-heuristic balance|power] [--seed S]\n"
               "         [--triangle-sampling area|solid_angle|auto]\n"
               "         [--sampler sobol|independent] [--probe-mapping latlong|angular]\n"
               "         [--probe-rotation DEG] [--probe-intensity K] [--exposure EV] [--threads N]\n"
               "         [--tile PX] [--max-depth D] [--rr-depth D] [--light-units photometric|watts]\n"
               "         [--light-sampler power|tree] [--mis-compensation on|off] [--mis-allocation even|adaptive]\n"
               "         [--variance] [--quiet]\n"
               "         [--camera-position X,Y,Z --camera-look-at X,Y,Z [--camera-up X,Y,Z] [--camera-yfov DEG]]\n"
               "         -o OUT.(exr|png)\n");
}

namespace {

namespace fs = std::filesystem;

std::string extensionOf(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower((unsigned char)c));
  return ext;
}

// "x,y,z" -> vec3 (as float, as the service's proto carries it).
// Checked before rendering, so that a typo in the path does not cost the
// render: the image is written only at the end.
void requireWritableOutput(const std::string& output) {
  std::error_code ec;
  if (fs::is_directory(output, ec)) throw InputError(output, "is a directory");
  fs::path folder = fs::path(output).parent_path();
  if (folder.empty()) folder = ".";
  if (!fs::is_directory(folder, ec)) throw InputError(output, "its folder " + folder.string() + " does not exist");
  if (::access(folder.c_str(), W_OK) != 0) throw InputError(output, "its folder " + folder.string() + " is not writable");
  if (fs::exists(output, ec) && ::access(output.c_str(), W_OK) != 0) throw InputError(output, "is not writable");
}

// The film (sums, squares, counts: 52 bytes a pixel) and the output image
// (up to 28 bytes a pixel with variance, and the writer's copy) are held at
// once: a size this machine (or the process's address-space limit) cannot
// hold is refused before rendering rather than failing at the end.
void requireMemoryFor(int width, int height, bool adaptive) {
  // A target-error film also keeps every rendered pass's sums (24 bytes a pixel).
  const double needed = double(width) * double(height) * (adaptive ? 120.0 : 96.0);
  double available = std::numeric_limits<double>::infinity();
  const long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && pageSize > 0) available = double(pages) * double(pageSize);
  rlimit limit{};
  if (getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY)
    available = std::min(available, double(limit.rlim_cur));
  if (needed > available) {
    char message[200];
    std::snprintf(message, sizeof message,
                  "a %dx%d image needs about %.1f GiB of memory to render; this machine has %.1f GiB", width,
                  height, needed / (1 << 30), available / (1 << 30));
    throw InputError("command line", message);
  }
}

vec3 parseVector(const std::string& text, const std::string& flag) {
  vec3 v;
  const char* p = text.c_str();
  for (int i = 0; i < 3; ++i) {
    char* end = nullptr;
    const double x = std::strtod(p, &end);
    if (end == p || !std::isfinite(x)) throw InputError("command line", flag + " expects x,y,z, got '" + text + "'");
    // The job API's bound: far inside single precision, so that a direction
    // between two such points is still finite.
    if (std::abs(x) > 1e12) throw InputError("command line", flag + " coordinates must lie within +-1e12");
    v[i] = float(x);
    p = end;
    if (i < 2) {
      if (*p != ',') throw InputError("command line", flag + " expects x,y,z, got '" + text + "'");
      ++p;
    }
  }
  if (*p != '\0') throw InputError("command line", flag + " expects x,y,z, got '" + text + "'");
  return v;
}

}  // namespace

int runRenderCommand(int argc, char** argv) {
  const Arguments args(argc, argv, 2,
                       {"--probe", "--width", "--height", "--spp", "--strategy", "--mis-heuristic", "--seed",
                        "--sampler", "--probe-mapping", "--probe-rotation", "--probe-intensity", "--exposure",
                        "--threads", "--tile", "--max-depth", "--rr-depth", "-o", "--output", "--camera-position",
                        "--camera-look-at", "--camera-up", "--camera-yfov", "--light-units", "--light-sampler",
                        "--mis-compensation", "--triangle-sampling", "--mis-allocation", "--target-error",
                        "--time-limit", "--samples-map"},
                       {"--variance", "--quiet"});
  if (args.positional().size() != 1) throw InputError("command line", "expected exactly one scene file");
  const std::string scenePath = args.positional()[0];
  const std::string output = args.get("-o", args.get("--output", ""));
  if (output.empty()) throw InputError("command line", "missing -o OUT.exr or -o OUT.png");
  const std::string outExt = extensionOf(output);
  if (outExt != ".exr" && outExt != ".png") throw InputError(output, "output must end in .exr or .png");
  requireWritableOutput(output);

  RenderSettings settings;
  settings.width = int(args.getInt("--width", 512, 1, 16384));
  settings.height = int(args.getInt("--height", 512, 1, 16384));
  // With a target, --spp is the cap: the target decides, unless it is out of reach.
  const bool hasTarget = args.get("--target-error").has_value();
  settings.spp = uint32_t(args.getInt("--spp", hasTarget ? 1024 : 64, 1, 1 << 20));
  if (hasTarget) {
    settings.stopping.targetError = args.getReal("--target-error", 0.0);
    // The job API's range.
    if (!(settings.stopping.targetError >= 1e-9 && settings.stopping.targetError <= 1.0))
      throw InputError("command line", "--target-error must be in [1e-9, 1] (a relative MSE, e.g. 1e-3)");
  }
  if (args.get("--time-limit")) {
    settings.timeLimitSeconds = args.getReal("--time-limit", 0.0);
    if (!(settings.timeLimitSeconds > 0.0 && settings.timeLimitSeconds <= 2592000.0))
      throw InputError("command line", "--time-limit must be a number of seconds in (0, 2592000]");
  }
  const std::string samplesMap = args.get("--samples-map", "");
  if (!samplesMap.empty()) {
    if (extensionOf(samplesMap) != ".png") throw InputError(samplesMap, "--samples-map must end in .png");
    requireWritableOutput(samplesMap);
  }
  settings.seed = uint64_t(args.getInt("--seed", 0, 0, (1LL << 62)));
  const std::string strategy = args.get("--strategy", "mis");
  auto s = parseStrategy(strategy);
  if (!s) throw InputError("command line", "unknown --strategy '" + strategy + "' (mis, bsdf or light)");
  settings.integrator.strategy = *s;
  const std::string heuristic = args.get("--mis-heuristic", "balance");
  if (heuristic == "power") settings.integrator.heuristic = MisHeuristic::Power;
  else if (heuristic != "balance") throw InputError("command line", "unknown --mis-heuristic '" + heuristic + "'");
  const std::string triangles =
      args.get("--triangle-sampling", triangleSamplingName(settings.integrator.triangleSampling));
  const std::optional<TriangleSampling> t = parseTriangleSampling(triangles);
  if (!t) throw InputError("command line", "unknown --triangle-sampling '" + triangles + "' (area, solid_angle or auto)");
  settings.integrator.triangleSampling = *t;
  const std::string allocation = args.get("--mis-allocation", misAllocationName(settings.integrator.allocation));
  const std::optional<MisAllocation> a = parseMisAllocation(allocation);
  if (!a) throw InputError("command line", "unknown --mis-allocation '" + allocation + "' (even or adaptive)");
  settings.integrator.allocation = *a;
  // Its pilot picks a rate per 8x8 block from both halves' samples, which
  // would tie each half's stopping to its own samples (docs/adaptive.md).
  if (*a == MisAllocation::Adaptive && args.get("--target-error"))
    throw InputError("command line", "--target-error cannot be combined with --mis-allocation adaptive");
  const std::string sampler = args.get("--sampler", "sobol");
  if (sampler == "independent") settings.sampler = SamplerKind::Independent;
  else if (sampler != "sobol") throw InputError("command line", "unknown --sampler '" + sampler + "'");
  const std::string lightSampler = args.get("--light-sampler", "power");
  const std::optional<LightSelection> selection = parseLightSelection(lightSampler);
  if (!selection) throw InputError("command line", "unknown --light-sampler '" + lightSampler + "' (power or tree)");
  settings.integrator.lightSelection = *selection;
  settings.integrator.maxDepth = int(args.getInt("--max-depth", 256, 0, 100000));
  settings.integrator.rrStartDepth = int(args.getInt("--rr-depth", 3, 0, 100000));
  if (auto position = args.get("--camera-position")) {
    CameraOverride c;
    c.position = parseVector(*position, "--camera-position");
    const auto lookAt = args.get("--camera-look-at");
    if (!lookAt) throw InputError("command line", "--camera-position needs --camera-look-at");
    c.lookAt = parseVector(*lookAt, "--camera-look-at");
    if (auto up = args.get("--camera-up")) c.up = parseVector(*up, "--camera-up");
    c.yfovDeg = float(args.getReal("--camera-yfov", 45.0));
    if (!(c.yfovDeg > 0.0f && c.yfovDeg < 180.0f)) throw InputError("command line", "--camera-yfov must be in (0, 180)");
    if (glm::length(c.lookAt - c.position) <= 0.0f) throw InputError("command line", "--camera-look-at must differ from --camera-position");
    settings.camera = c;
  } else if (args.get("--camera-look-at") || args.get("--camera-up") || args.get("--camera-yfov")) {
    throw InputError("command line", "camera options need --camera-position");
  }
  const int threads = int(args.getInt("--threads", 0, 0, 4096));
  const int tile = int(args.getInt("--tile", 32, 1, 16384));
  if (settings.stopping.adaptive() && tile % kDecisionBlock != 0)
    throw InputError("command line", "--tile must be a multiple of 8 with --target-error (it decides per 8x8 block)");
  const float exposure = float(args.getReal("--exposure", 0.0));
  const bool quiet = args.has("--quiet");

  EnvironmentOptions envOptions;
  if (auto m = args.get("--probe-mapping")) {
    envOptions.mapping = parseProbeMapping(*m);
    if (!envOptions.mapping) throw InputError("command line", "unknown --probe-mapping '" + *m + "' (latlong or angular)");
  }
  envOptions.rotationDeg = float(args.getReal("--probe-rotation", 0.0));
  if (!std::isfinite(envOptions.rotationDeg)) throw InputError("command line", "--probe-rotation is too large for single precision");
  envOptions.intensity = float(args.getReal("--probe-intensity", 1.0));
  if (!std::isfinite(envOptions.intensity)) throw InputError("command line", "--probe-intensity is too large for single precision");
  if (envOptions.intensity < 0.0f) throw InputError("command line", "--probe-intensity must be >= 0");
  const std::string compensation = args.get("--mis-compensation", "on");
  if (compensation != "on" && compensation != "off")
    throw InputError("command line", "unknown --mis-compensation '" + compensation + "' (on or off)");
  // Only MIS uses the compensated table: other strategies do not build it.
  envOptions.misCompensation = compensation == "on" && settings.integrator.strategy == Strategy::Mis;
  GltfLoadOptions gltfOptions;
  const std::string units = args.get("--light-units", "photometric");
  const std::optional<LightUnits> lightUnits = parseLightUnits(units);
  if (!lightUnits) throw InputError("command line", "unknown --light-units '" + units + "' (photometric or watts)");
  gltfOptions.lightUnits = *lightUnits;
  requireMemoryFor(settings.width, settings.height, settings.stopping.adaptive());

  const auto start = std::chrono::steady_clock::now();
  SceneBuilder builder;
  loadGltfFile(scenePath, builder, gltfOptions);
  if (auto probe = args.get("--probe")) builder.setEnvironment(Environment::load(*probe, envOptions));
  std::unique_ptr<Scene> scene = builder.build();
  if (!quiet)
    for (const std::string& w : scene->warnings) std::fprintf(stderr, "warning: %s: %s\n", scenePath.c_str(), w.c_str());
  const auto loaded = std::chrono::steady_clock::now();

  PathCounters counters;
  RenderReport report;
  const Film film = renderImage(*scene, settings, tile, threads,
                                [&](const Film&, const RenderProgress& p) {
                                  if (quiet) return;
                                  std::fprintf(stderr, "\rpass %zu/%zu  %u spp", p.passIndex + 1, p.passCount,
                                               p.samplesDone);
                                  if (p.errorEstimate >= 0.0) std::fprintf(stderr, "  error %.3g", p.errorEstimate);
                                  if (settings.stopping.adaptive())
                                    std::fprintf(stderr, " (target %.3g), %zu tiles rendering ",
                                                 settings.stopping.targetError, p.tilesActive);
                                },
                                &counters, &report);
  const auto rendered = std::chrono::steady_clock::now();
  if (!quiet) std::fprintf(stderr, "\n");

  try {
    if (outExt == ".exr") {
      // Where samples differ from pixel to pixel the count is part of the image.
      ExrLayers layers = film.toExr(args.has("--variance"));
      if (settings.stopping.adaptive() || settings.timeLimitSeconds > 0.0)
        layers.sampleCount.assign(film.counts().begin(), film.counts().end());
      auto general = [](double v) {
        char text[32];
        std::snprintf(text, sizeof text, "%.6g", v);
        return std::string(text);
      };
      if (settings.stopping.adaptive()) layers.metadata["target_error"] = general(settings.stopping.targetError);
      if (report.errorEstimate >= 0.0) layers.metadata["error_estimate"] = general(report.errorEstimate);
      layers.metadata["stop_reason"] = stopReasonName(report.reason);
      layers.metadata["strategy"] = strategyName(settings.integrator.strategy);
      layers.metadata["spp"] = std::to_string(settings.spp);
      layers.metadata["seed"] = std::to_string(settings.seed);
      // Only where it changed the sampling: an image it did not touch (no
      // probe, a uniform one, another strategy, the option off) keeps its bits.
      if (scene->environment && scene->environment->isCompensated()) layers.metadata["mis_compensation"] = "on";
      writeExr(output, layers);
    } else {
      writePng(output, film.width(), film.height(), film.mean(), exposure);
    }
    if (!samplesMap.empty())
      writePng(samplesMap, film.width(), film.height(), samplesHeatMap(film, settings.spp), 0.0f);
  } catch (const std::runtime_error& e) {
    // The writers name the path already; an unwritable output is the user's input.
    std::string message = e.what();
    if (message.rfind(output + ": ", 0) == 0) message = message.substr(output.size() + 2);
    throw InputError(output, message);
  }

  const double renderSeconds = std::chrono::duration<double>(rendered - loaded).count();
  const double loadSeconds = std::chrono::duration<double>(loaded - start).count();
  const uint64_t rays = counters.rays.intersect + counters.rays.occluded;
  if (film.nonFinite() > 0)
    std::fprintf(stderr, "warning: %llu non-finite sample(s) were dropped (a bug: please report the scene)\n",
                 (unsigned long long)film.nonFinite());
  if (!quiet && (settings.stopping.adaptive() || settings.timeLimitSeconds > 0.0)) {
    double samples = 0.0;
    for (uint32_t c : film.counts()) samples += c;
    std::fprintf(stderr, "stopped by %s: estimated relMSE %.3g, %.1f samples per pixel on average (cap %u)\n",
                 stopReasonName(report.reason), report.errorEstimate, samples / double(film.counts().size()),
                 settings.spp);
  }
  if (!quiet)
    std::fprintf(stderr,
                 "rendered %dx%d at %u spp (%s) in %.3f s (load %.3f s): %.3f Mpaths/s, %.3f Mrays/s, %.2f rays/path, "
                 "Embree %s kernels -> %s\n",
                 settings.width, settings.height, settings.spp, strategyName(settings.integrator.strategy),
                 renderSeconds, loadSeconds, counters.paths / renderSeconds * 1e-6, rays / renderSeconds * 1e-6,
                 counters.paths ? double(rays) / counters.paths : 0.0, embreeKernels().isa.c_str(), output.c_str());
  return 0;
}

}  // namespace tessera
