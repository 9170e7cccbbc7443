#include "job_spec.h"

#include <cmath>
#include <set>

#include "service_error.h"
#include "storage/asset_store.h"

namespace tessera {

namespace {

using json = nlohmann::json;

const json* field(const json& body, const char* name) {
  auto it = body.find(name);
  return it == body.end() || it->is_null() ? nullptr : &*it;
}

long long integer(const json& body, const char* name, long long fallback, long long lo, long long hi, bool required = false) {
  const json* v = field(body, name);
  if (!v) {
    if (required) throw badRequest(std::string("'") + name + "' is required");
    return fallback;
  }
  if (v->is_number_float()) {
    const double d = v->get<double>();
    if (!std::isfinite(d) || d != std::floor(d)) throw unprocessable(std::string("'") + name + "' must be an integer");
    if (d < double(lo) || d > double(hi))
      throw unprocessable(std::string("'") + name + "' must be between " + std::to_string(lo) + " and " + std::to_string(hi));
    return (long long)d;
  }
  if (!v->is_number_integer()) throw badRequest(std::string("'") + name + "' must be an integer");
  if (v->is_number_unsigned() && v->get<unsigned long long>() > (unsigned long long)hi)
    throw unprocessable(std::string("'") + name + "' must be between " + std::to_string(lo) + " and " + std::to_string(hi));
  const long long x = v->get<long long>();
  if (x < lo || x > hi)
    throw unprocessable(std::string("'") + name + "' must be between " + std::to_string(lo) + " and " + std::to_string(hi));
  return x;
}

double real(const json& body, const char* name, double fallback) {
  const json* v = field(body, name);
  if (!v) return fallback;
  if (!v->is_number()) throw badRequest(std::string("'") + name + "' must be a number");
  const double d = v->get<double>();
  if (!std::isfinite(d)) throw unprocessable(std::string("'") + name + "' must be finite");
  return d;
}

std::string text(const json& body, const char* name, const std::string& fallback, bool required = false) {
  const json* v = field(body, name);
  if (!v) {
    if (required) throw badRequest(std::string("'") + name + "' is required");
    return fallback;
  }
  if (!v->is_string()) throw badRequest(std::string("'") + name + "' must be a string");
  return v->get<std::string>();
}

std::string oneOf(const std::string& value, const char* name, std::initializer_list<const char*> allowed) {
  std::string list;
  for (const char* a : allowed) {
    if (value == a) return value;
    list += std::string(list.empty() ? "" : ", ") + a;
  }
  throw unprocessable(std::string("unknown ") + name + " '" + value + "' (" + list + ")");
}

}  // namespace

json JobSpec::toJson() const {
  json j = {{"scene", scene}, {"width", width}, {"height", height}, {"spp", spp}, {"strategy", strategy},
            {"mis_heuristic", misHeuristic}, {"sampler", sampler}, {"seed", seed}, {"tile", tile},
            {"priority", priority}, {"max_depth", maxDepth}, {"rr_depth", rrDepth}};
  if (!probe.empty()) {
    j["probe"] = probe;
    j["probe_mapping"] = probeMapping.empty() ? json(nullptr) : json(probeMapping);
    j["probe_rotation_deg"] = probeRotationDeg;
    j["probe_intensity"] = probeIntensity;
  }
  return j;
}

JobSpec JobSpec::parse(const json& body, const JobLimits& limits, const AssetStore& assets) {
  if (!body.is_object()) throw badRequest("the job must be a JSON object");
  static const std::set<std::string> known = {"scene", "probe", "width", "height", "spp", "strategy", "mis_heuristic",
                                              "sampler", "seed", "tile", "camera", "probe_mapping",
                                              "probe_rotation_deg", "probe_intensity", "priority", "max_depth", "rr_depth"};
  for (auto it = body.begin(); it != body.end(); ++it)
    if (!known.count(it.key())) throw unprocessable("unknown field '" + it.key() + "'");
  if (field(body, "camera")) throw unprocessable("'camera' overrides are not supported yet: the scene's camera is used");

  JobSpec s;
  s.scene = text(body, "scene", "", true);
  if (!assets.scene(s.scene)) throw notFound("scene '" + s.scene + "' does not exist");
  s.probe = text(body, "probe", "");
  if (!s.probe.empty() && !assets.probe(s.probe)) throw notFound("probe '" + s.probe + "' does not exist");
  s.width = int(integer(body, "width", 0, 1, limits.maxWidth, true));
  s.height = int(integer(body, "height", 0, 1, limits.maxHeight, true));
  s.spp = uint32_t(integer(body, "spp", 0, 1, limits.maxSpp, true));
  if (uint64_t(s.width) * uint64_t(s.height) * s.spp > limits.maxSamplesTotal)
    throw unprocessable("width x height x spp exceeds the limit of " + std::to_string(limits.maxSamplesTotal) + " samples");
  s.strategy = oneOf(text(body, "strategy", "mis"), "strategy", {"mis", "bsdf", "light"});
  s.misHeuristic = oneOf(text(body, "mis_heuristic", "balance"), "mis_heuristic", {"balance", "power"});
  s.sampler = oneOf(text(body, "sampler", "sobol"), "sampler", {"sobol", "independent"});
  s.seed = uint64_t(integer(body, "seed", 0, 0, (1LL << 62)));
  s.tile = int(integer(body, "tile", 32, 8, 256));
  s.priority = int(integer(body, "priority", 0, -1000000, 1000000));
  s.maxDepth = int(integer(body, "max_depth", 256, 0, 100000));
  s.rrDepth = int(integer(body, "rr_depth", 3, 0, 100000));
  const std::string mapping = text(body, "probe_mapping", "");
  if (!mapping.empty()) s.probeMapping = oneOf(mapping, "probe_mapping", {"latlong", "angular"});
  s.probeRotationDeg = real(body, "probe_rotation_deg", 0.0);
  s.probeIntensity = real(body, "probe_intensity", 1.0);
  if (s.probeIntensity < 0) throw unprocessable("'probe_intensity' must be >= 0");
  if (s.probe.empty() && (!mapping.empty() || field(body, "probe_rotation_deg") || field(body, "probe_intensity")))
    throw unprocessable("probe settings given without a 'probe'");
  return s;
}

}  // namespace tessera
