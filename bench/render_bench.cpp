// tessera-bench-render: how fast the path tracer renders the bundled scenes,
// and how close its ray rate comes to raw Embree on the same geometry.
//
// For each scene it renders a fixed size and spp on all cores (the offline
// CLI's code path, renderImage), then, in the same process, traces exactly as
// many rays as the path tracer did (its intersect count of nearest-hit rays,
// its occluded count of shadow rays), taken from the path tracer's own rays
// (recorded from a few-spp render of the same image, ray_pool.h), three ways:
//   raw Embree:    rtcIntersect1 / rtcOccluded1 in a loop with no Tessera
//                  code in it, on an RTCScene of its own (raw_embree.h);
//   raw packets:   the same through rtcIntersect8 / rtcOccluded8, eight
//                  consecutive recorded rays a packet, as the path tracer
//                  traces its waves (path_wave.h);
//   Scene wrapper: the same rays through Scene::intersect / Scene::occluded,
//                  one by one, with the hit-point reconstruction.
// efficiency = path tracer rays/s / raw Embree rays/s (for the same mix of
// intersect and occluded rays): the share of render time that one-ray tracing
// alone would take. Against the raw packets, the share that the path tracer's
// own kind of tracing takes. Each measurement is repeated; medians are
// reported.
#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "ray_pool.h"
#include "raw_embree.h"
#include "render/embree_device.h"
#include "render/gltf_loader.h"
#include "render/render.h"
#include "render/scene_builder.h"
#include "render/scrambled_sobol.h"

namespace {

// Samples per pixel of the render whose rays are recorded for the raw harness.
constexpr uint32_t kRecordedSpp = 4;

struct Options {
  std::string scenesDir;
  std::string csvPath;
  int width = 256, height = 256;
  uint32_t spp = 64;
  int threads = 0;
  int repeat = 3;
  std::vector<tessera::SamplerKind> samplers = {tessera::SamplerKind::Sobol, tessera::SamplerKind::Independent};
  size_t poolRays = size_t(1) << 22;  // per kind; traced cyclically when the path tracer traced more
  std::vector<std::string> only;      // scene files to run; empty = all
};

struct SceneSpec {
  const char* file;
  const char* probe;  // nullptr: none
};

const SceneSpec kScenes[] = {
    {"cornell.glb", nullptr},
    {"cornell_glossy.glb", nullptr},
    {"probe_scene.glb", "sky.hdr"},
};

void usage() {
  std::fprintf(stderr,
               "usage: tessera-bench-render --scenes DIR [--quick] [--width W] [--height H] [--spp N]\n"
               "         [--threads N] [--repeat N] [--pool-rays N] [--sampler sobol|independent|both]\n"
               "         [--scene FILE]... [--csv OUT.csv]\n"
               "  full default: 256x256 @ 64 spp, 3 repeats; --quick: 128x128 @ 16 spp, 3 repeats;\n"
               "  both samplers by default (the CLI's default is sobol)\n");
}

Options parse(int argc, char** argv) {
  Options o;
  auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc) throw std::invalid_argument(std::string("missing value after ") + argv[i]);
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scenes") o.scenesDir = value(i);
    else if (a == "--csv") o.csvPath = value(i);
    else if (a == "--width") o.width = std::stoi(value(i));
    else if (a == "--height") o.height = std::stoi(value(i));
    else if (a == "--spp") o.spp = uint32_t(std::stoul(value(i)));
    else if (a == "--threads") o.threads = std::stoi(value(i));
    else if (a == "--repeat") o.repeat = std::max(1, std::stoi(value(i)));
    else if (a == "--pool-rays") o.poolRays = size_t(std::stoull(value(i)));
    else if (a == "--scene") o.only.push_back(value(i));
    else if (a == "--sampler") {
      const std::string s = value(i);
      if (s == "sobol") o.samplers = {tessera::SamplerKind::Sobol};
      else if (s == "independent") o.samplers = {tessera::SamplerKind::Independent};
      else if (s != "both") throw std::invalid_argument("unknown --sampler " + s + " (sobol, independent or both)");
    }
    else if (a == "--quick") {
      o.width = o.height = 128;
      o.spp = 16;
    } else if (a == "-h" || a == "--help") {
      usage();
      std::exit(0);
    } else {
      throw std::invalid_argument("unknown argument " + a);
    }
  }
  if (o.scenesDir.empty()) throw std::invalid_argument("--scenes DIR is required");
  if (o.width < 1 || o.height < 1 || o.spp < 1 || o.poolRays < 1) throw std::invalid_argument("sizes must be >= 1");
  return o;
}

const char* samplerName(tessera::SamplerKind k) {
  return k == tessera::SamplerKind::Sobol ? "sobol" : "independent";
}

std::string loadAverage() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  if (!(f >> a >> b >> c)) return "n/a";
  return a + " " + b + " " + c;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// The same rays through Tessera's Scene::intersect / occluded (with hit-point reconstruction).
bench::TraceResult wrappedTrace(const tessera::Scene& scene, const std::vector<bench::CompactRay>& pool,
                                uint64_t count, int threads, bool occlusion) {
  bench::TraceResult result;
  result.rays = count;
  if (pool.empty() || count == 0) return result;
  std::atomic<uint64_t> hits{0};
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  const double cpuStart = bench::processCpuSeconds();
  const auto start = std::chrono::steady_clock::now();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<uint64_t>(0, count, 4096), [&](const tbb::blocked_range<uint64_t>& r) {
      tessera::RayCounters counters;
      uint64_t local = 0;
      uint64_t i = r.begin() % pool.size();
      for (uint64_t n = r.begin(); n < r.end(); ++n) {
        const bench::CompactRay& cr = pool[i];
        const tessera::vec3 o(cr.org[0], cr.org[1], cr.org[2]), d(cr.dir[0], cr.dir[1], cr.dir[2]);
        if (occlusion) {
          local += scene.occluded(o, d, cr.tfar, counters) ? 1 : 0;
        } else {
          tessera::SurfacePoint sp;
          local += scene.intersect(o, d, cr.tfar, sp, counters) ? 1 : 0;
        }
        if (++i == pool.size()) i = 0;
      }
      hits.fetch_add(local, std::memory_order_relaxed);
    });
  });
  result.seconds = seconds(start, std::chrono::steady_clock::now());
  result.cpuSeconds = bench::processCpuSeconds() - cpuStart;
  result.hits = hits.load();
  return result;
}

struct Row {
  std::string scene, sampler, load;
  size_t triangles = 0;
  double renderMs = 0, renderMsMin = 0, renderMsMax = 0;
  uint64_t paths = 0, intersect = 0, occluded = 0;
  double rawIntersectS = 0, rawOccludedS = 0, wrapIntersectS = 0, wrapOccludedS = 0;
  double raw8IntersectS = 0, raw8OccludedS = 0;  // packets of eight, as the path tracer traces
  double renderCpuS = 0, rawCpuS = 0;  // CPU seconds: render; raw intersect + occluded
  double rawHitFraction = 0, rawBlockedFraction = 0;

  double renderS() const { return renderMs * 1e-3; }
  uint64_t rays() const { return intersect + occluded; }
  double pathsPerS() const { return paths / renderS(); }
  double raysPerS() const { return rays() / renderS(); }
  double raysPerPath() const { return paths ? double(rays()) / paths : 0.0; }
  static double rate(uint64_t n, double s) { return s > 0 ? n / s : 0.0; }
  double rawMix() const { return rate(rays(), rawIntersectS + rawOccludedS); }
  double raw8Mix() const { return rate(rays(), raw8IntersectS + raw8OccludedS); }
  double efficiency8() const { return raw8Mix() > 0 ? raysPerS() / raw8Mix() : 0.0; }
  double wrapMix() const { return rate(rays(), wrapIntersectS + wrapOccludedS); }
  double efficiency() const { return rawMix() > 0 ? raysPerS() / rawMix() : 0.0; }
  double efficiencyCpu() const { return renderCpuS > 0 ? rawCpuS / renderCpuS : 0.0; }
  double pathsPerCpuS() const { return renderCpuS > 0 ? paths / renderCpuS : 0.0; }
};

Row benchScene(const Options& opt, const SceneSpec& spec, tessera::SamplerKind sampler) {
  Row row;
  row.scene = spec.file;
  row.sampler = samplerName(sampler);
  const std::string path = opt.scenesDir + "/" + spec.file;
  tessera::SceneBuilder builder;
  tessera::loadGltfFile(path, builder);
  if (spec.probe)
    builder.setEnvironment(tessera::Environment::load(opt.scenesDir + "/" + spec.probe, tessera::EnvironmentOptions{}));
  std::unique_ptr<tessera::Scene> scene = builder.build();
  row.triangles = scene->triangles.size();

  tessera::RenderSettings settings;  // the CLI's defaults: MIS (balance), RR from depth 3
  settings.sampler = sampler;
  settings.width = opt.width;
  settings.height = opt.height;
  settings.spp = opt.spp;

  // Warm-up: threads, caches, page faults.
  {
    tessera::RenderSettings w = settings;
    w.width = w.height = 32;
    w.spp = 2;
    tessera::renderImage(*scene, w, 32, opt.threads);
  }

  std::vector<float> positions;
  std::vector<uint32_t> indices;
  bench::flattenGeometry(*scene, positions, indices);
  const bench::RawEmbreeScene raw(positions, indices);

  std::vector<double> renderMs, ri, ro, wi, wo, r8i, r8o, renderCpu, rawCpu;
  std::vector<bench::CompactRay> intersectPool, occludedPool;
  row.load = loadAverage();
  for (int rep = 0; rep < opt.repeat; ++rep) {
    tessera::PathCounters counters;
    const double c0 = bench::processCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    const tessera::Film film = tessera::renderImage(*scene, settings, 32, opt.threads, {}, &counters);
    const auto t1 = std::chrono::steady_clock::now();
    renderCpu.push_back(bench::processCpuSeconds() - c0);
    renderMs.push_back(seconds(t0, t1) * 1e3);
    row.paths = counters.paths;
    row.intersect = counters.rays.intersect;
    row.occluded = counters.rays.occluded;
    if (film.nonFinite() > 0) std::fprintf(stderr, "warning: %s: %llu non-finite samples\n", spec.file,
                                           (unsigned long long)film.nonFinite());

    if (rep == 0) {  // ray counts are deterministic: generate the pools once
      bench::RayPools pools = bench::recordPathTracerRays(*scene, settings, std::min(opt.spp, kRecordedSpp), opt.poolRays);
      intersectPool = std::move(pools.intersect);
      occludedPool = std::move(pools.occluded);
      raw.intersect(intersectPool, std::min<uint64_t>(intersectPool.size(), 1 << 16), opt.threads);  // warm-up
      raw.occluded(occludedPool, std::min<uint64_t>(occludedPool.size(), 1 << 16), opt.threads);
    }
    const bench::TraceResult a = raw.intersect(intersectPool, row.intersect, opt.threads);
    const bench::TraceResult b = raw.occluded(occludedPool, row.occluded, opt.threads);
    const bench::TraceResult c = wrappedTrace(*scene, intersectPool, row.intersect, opt.threads, false);
    const bench::TraceResult d = wrappedTrace(*scene, occludedPool, row.occluded, opt.threads, true);
    const bench::TraceResult e = raw.intersect8(intersectPool, row.intersect, opt.threads);
    const bench::TraceResult f = raw.occluded8(occludedPool, row.occluded, opt.threads);
    r8i.push_back(e.seconds);
    r8o.push_back(f.seconds);
    ri.push_back(a.seconds);
    ro.push_back(b.seconds);
    wi.push_back(c.seconds);
    wo.push_back(d.seconds);
    rawCpu.push_back(a.cpuSeconds + b.cpuSeconds);
    row.rawHitFraction = a.rays ? double(a.hits) / a.rays : 0.0;
    row.rawBlockedFraction = b.rays ? double(b.hits) / b.rays : 0.0;
  }
  row.renderMs = median(renderMs);
  row.renderMsMin = *std::min_element(renderMs.begin(), renderMs.end());
  row.renderMsMax = *std::max_element(renderMs.begin(), renderMs.end());
  row.rawIntersectS = median(ri);
  row.rawOccludedS = median(ro);
  row.raw8IntersectS = median(r8i);
  row.raw8OccludedS = median(r8o);
  row.wrapIntersectS = median(wi);
  row.wrapOccludedS = median(wo);
  row.renderCpuS = median(renderCpu);
  row.rawCpuS = median(rawCpu);
  return row;
}

void print(const Options& opt, const Row& r) {
  const auto M = [](double x) { return x * 1e-6; };
  std::printf("%s, %s sampler  (%zu triangles)  %dx%d @ %u spp, load average %s\n", r.scene.c_str(),
              r.sampler.c_str(), r.triangles, opt.width, opt.height, opt.spp, r.load.c_str());
  std::printf("  path tracer   %9.1f ms/image (min %.1f, max %.1f)  %7.3f Mpaths/s  %7.2f Mrays/s  %.2f rays/path\n",
              r.renderMs, r.renderMsMin, r.renderMsMax, M(r.pathsPerS()), M(r.raysPerS()), r.raysPerPath());
  std::printf("                %.2f M intersect + %.2f M occluded rays\n", M(double(r.intersect)), M(double(r.occluded)));
  std::printf("  raw Embree    intersect %7.2f Mrays/s  occluded %7.2f Mrays/s  same mix %7.2f Mrays/s"
              "  (%.0f%% hit, %.0f%% blocked)\n",
              M(Row::rate(r.intersect, r.rawIntersectS)), M(Row::rate(r.occluded, r.rawOccludedS)), M(r.rawMix()),
              100 * r.rawHitFraction, 100 * r.rawBlockedFraction);
  std::printf("  raw packets   intersect %7.2f Mrays/s  occluded %7.2f Mrays/s  same mix %7.2f Mrays/s"
              "  (rtcIntersect8 / rtcOccluded8)\n",
              M(Row::rate(r.intersect, r.raw8IntersectS)), M(Row::rate(r.occluded, r.raw8OccludedS)), M(r.raw8Mix()));
  std::printf("  Scene wrapper intersect %7.2f Mrays/s  occluded %7.2f Mrays/s  same mix %7.2f Mrays/s\n",
              M(Row::rate(r.intersect, r.wrapIntersectS)), M(Row::rate(r.occluded, r.wrapOccludedS)), M(r.wrapMix()));
  std::printf("  efficiency    %.1f%% of raw Embree rays/s (tracing alone would take %.1f of the %.1f ms);"
              " %.1f%% of raw packets (%.1f ms)\n",
              100 * r.efficiency(), (r.rawIntersectS + r.rawOccludedS) * 1e3, r.renderMs, 100 * r.efficiency8(),
              (r.raw8IntersectS + r.raw8OccludedS) * 1e3);
  std::printf("  CPU time      render %.2f s (%.3f Mpaths per CPU-second), raw Embree %.2f s: efficiency %.1f%%\n\n",
              r.renderCpuS, M(r.pathsPerCpuS()), r.rawCpuS, 100 * r.efficiencyCpu());
}

void writeCsv(const Options& opt, const std::vector<Row>& rows, int threads) {
  std::ofstream f(opt.csvPath);
  if (!f) throw std::runtime_error("cannot write " + opt.csvPath);
  f << "scene,sampler,triangles,width,height,spp,threads,repeats,render_ms,render_ms_min,render_ms_max,mpaths_per_s,"
       "mrays_per_s,intersect_rays,occluded_rays,rays_per_path,raw_intersect_mrays_s,raw_occluded_mrays_s,"
       "raw_mix_mrays_s,wrapped_intersect_mrays_s,wrapped_occluded_mrays_s,wrapped_mix_mrays_s,efficiency,"
       "render_cpu_s,raw_cpu_s,mpaths_per_cpu_s,efficiency_cpu,loadavg_1m,raw8_intersect_mrays_s,raw8_occluded_mrays_s,"
       "raw8_mix_mrays_s,efficiency_packets8\n";
  for (const Row& r : rows) {
    char line[1024];
    std::snprintf(line, sizeof line,
                  "%s,%s,%zu,%d,%d,%u,%d,%d,%.3f,%.3f,%.3f,%.4f,%.4f,%llu,%llu,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%s,"
                  "%.4f,%.4f,%.4f,%.4f\n",
                  r.scene.c_str(), r.sampler.c_str(), r.triangles, opt.width, opt.height, opt.spp, threads, opt.repeat, r.renderMs,
                  r.renderMsMin, r.renderMsMax, r.pathsPerS() * 1e-6, r.raysPerS() * 1e-6,
                  (unsigned long long)r.intersect, (unsigned long long)r.occluded, r.raysPerPath(),
                  Row::rate(r.intersect, r.rawIntersectS) * 1e-6, Row::rate(r.occluded, r.rawOccludedS) * 1e-6,
                  r.rawMix() * 1e-6, Row::rate(r.intersect, r.wrapIntersectS) * 1e-6,
                  Row::rate(r.occluded, r.wrapOccludedS) * 1e-6, r.wrapMix() * 1e-6, r.efficiency(), r.renderCpuS,
                  r.rawCpuS, r.pathsPerCpuS() * 1e-6, r.efficiencyCpu(),
                  r.load.substr(0, r.load.find(' ')).c_str(), Row::rate(r.intersect, r.raw8IntersectS) * 1e-6,
                  Row::rate(r.occluded, r.raw8OccludedS) * 1e-6, r.raw8Mix() * 1e-6, r.efficiency8());
    f << line;
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options opt = parse(argc, argv);
    const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
    std::printf(
        "tessera-bench-render: %d thread(s), %d repeat(s) (medians), Embree %s kernels, Sobol scrambles %s, load "
        "average %s\n\n",
        threads, opt.repeat, tessera::embreeKernels().isa.c_str(),
        tessera::scrambled_sobol::pairsRunInVectors() ? "in AVX2 registers" : "one by one", loadAverage().c_str());
    std::vector<Row> rows;
    for (const SceneSpec& spec : kScenes) {
      if (!opt.only.empty() && std::find(opt.only.begin(), opt.only.end(), spec.file) == opt.only.end()) continue;
      for (tessera::SamplerKind sampler : opt.samplers) {
        rows.push_back(benchScene(opt, spec, sampler));
        print(opt, rows.back());
        std::fflush(stdout);
      }
    }
    if (rows.empty()) throw std::invalid_argument("no scene selected");
    if (!opt.csvPath.empty()) {
      writeCsv(opt, rows, threads);
      std::printf("wrote %s\n", opt.csvPath.c_str());
    }
    return 0;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "tessera-bench-render: %s\n", e.what());
    usage();
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tessera-bench-render: %s\n", e.what());
    return 1;
  }
}
