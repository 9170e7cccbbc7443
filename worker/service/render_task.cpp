#include "render_task.h"

#include "render/errors.h"

namespace tessera {

RenderSettings settingsFromTask(const proto::RenderTask& t) {
  RenderSettings s;
  s.width = int(t.width());
  s.height = int(t.height());
  s.spp = t.sample_end();
  s.seed = t.seed();
  auto strategy = parseStrategy(t.strategy().empty() ? "mis" : t.strategy());
  if (!strategy) throw InputError("task", "unknown strategy '" + t.strategy() + "'");
  s.integrator.strategy = *strategy;
  if (t.mis_heuristic() == "power") s.integrator.heuristic = MisHeuristic::Power;
  else if (!t.mis_heuristic().empty() && t.mis_heuristic() != "balance")
    throw InputError("task", "unknown MIS heuristic '" + t.mis_heuristic() + "'");
  if (!t.triangle_sampling().empty()) {
    const std::optional<TriangleSampling> triangles = parseTriangleSampling(t.triangle_sampling());
    if (!triangles) throw InputError("task", "unknown triangle sampling '" + t.triangle_sampling() + "'");
    s.integrator.triangleSampling = *triangles;
  }
  const std::optional<MisAllocation> allocation = parseMisAllocation(t.mis_allocation().empty() ? "even" : t.mis_allocation());
  if (!allocation) throw InputError("task", "unknown MIS allocation '" + t.mis_allocation() + "'");
  s.integrator.allocation = *allocation;
  if (t.sampler() == "independent") s.sampler = SamplerKind::Independent;
  else if (!t.sampler().empty() && t.sampler() != "sobol") throw InputError("task", "unknown sampler '" + t.sampler() + "'");
  if (t.has_camera()) {
    const proto::CameraOverride& c = t.camera();
    if (c.position_size() != 3 || c.look_at_size() != 3 || c.up_size() != 3)
      throw InputError("task", "camera override needs position, look_at and up with 3 numbers each");
    CameraOverride o;
    o.position = vec3(c.position(0), c.position(1), c.position(2));
    o.lookAt = vec3(c.look_at(0), c.look_at(1), c.look_at(2));
    o.up = vec3(c.up(0), c.up(1), c.up(2));
    o.yfovDeg = c.yfov_deg();
    s.camera = o;
  }
  const std::optional<LightSelection> selection = parseLightSelection(t.light_sampler().empty() ? "power" : t.light_sampler());
  if (!selection) throw InputError("task", "unknown light sampler '" + t.light_sampler() + "'");
  s.integrator.lightSelection = *selection;
  s.integrator.maxDepth = t.max_depth();
  s.integrator.rrStartDepth = t.rr_depth();
  return s;
}

EnvironmentOptions environmentOptionsFromTask(const proto::RenderTask& t) {
  EnvironmentOptions o;
  if (!t.probe().mapping().empty()) {
    o.mapping = parseProbeMapping(t.probe().mapping());
    if (!o.mapping) throw InputError("task", "unknown probe mapping '" + t.probe().mapping() + "'");
  }
  o.rotationDeg = t.probe().rotation_deg();
  o.intensity = t.probe().intensity();
  o.misCompensation = misCompensationFromTask(t);
  return o;
}

bool misCompensationFromTask(const proto::RenderTask& t) {
  // Only MIS uses the compensated table: other strategies do not build it.
  return t.mis_compensation() && (t.strategy().empty() || t.strategy() == "mis");
}

GltfLoadOptions gltfOptionsFromTask(const proto::RenderTask& t) {
  GltfLoadOptions o;
  const std::optional<LightUnits> units = parseLightUnits(t.light_units().empty() ? "photometric" : t.light_units());
  if (!units) throw InputError("task", "unknown light units '" + t.light_units() + "'");
  o.lightUnits = *units;
  return o;
}

TileRect rectFromTask(const proto::RenderTask& t) {
  return TileRect{int(t.x0()), int(t.y0()), int(t.x1()), int(t.y1())};
}

std::string assetPath(const std::string& dataDir, const proto::AssetRef& ref) {
  const char* folder = ref.kind() == proto::AssetRef::SCENE ? "scenes" : "probes";
  return dataDir + "/" + folder + "/" + ref.id() + "/" + ref.file_name();
}

}  // namespace tessera
