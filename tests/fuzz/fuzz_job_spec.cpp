// A job as POST /api/v1/jobs takes it: the body parsed as JSON, then
// JobSpec::parse under the default limits against an asset store holding
// one scene and one probe (the ids the seeds use). A spec that parses must
// persist and parse back to itself: the server restarts jobs from it.
#include <stdlib.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "jobs/job_spec.h"
#include "service_error.h"
#include "storage/asset_store.h"

namespace {

const std::string kScene(64, 'a'), kProbe(64, 'b');

// A data folder as the asset store leaves it after one upload of each kind.
struct Assets {
  std::filesystem::path dir;
  tessera::AssetStore* store = nullptr;
  Assets() {
    char tmpl[] = "/tmp/tessera-fuzz-assets-XXXXXX";
    if (!mkdtemp(tmpl)) std::abort();
    dir = tmpl;
    std::filesystem::create_directories(dir / "scenes" / kScene);
    std::filesystem::create_directories(dir / "probes" / kProbe);
    std::ofstream(dir / "scenes" / kScene / "meta.json")
        << R"({"id":")" << kScene << R"(","file":"scene.glb","triangles":12,"emitters":2,"cameras":1,"warnings":[]})";
    std::ofstream(dir / "probes" / kProbe / "meta.json")
        << R"({"id":")" << kProbe << R"(","file":"probe.hdr","width":64,"height":32,"mapping":"latlong",)"
        << R"("brightest_texel":4000.0,"luminance_integral":{"latlong":900.0}})";
    store = new tessera::AssetStore(dir.string(), tessera::ValidatorOptions{});
  }
  ~Assets() {
    delete store;
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Assets assets;
  const nlohmann::json body = nlohmann::json::parse(data, data + size, nullptr, false);
  if (body.is_discarded()) return 0;  // the API answers 400 before the spec is looked at
  tessera::JobSpec spec;
  try {
    spec = tessera::JobSpec::parse(body, tessera::JobLimits{}, *assets.store);
  } catch (const tessera::ServiceError&) {
    return 0;  // the contract: a bad spec is a ServiceError (400, 404, 422), nothing else
  }
  const nlohmann::json persisted = spec.toJson();
  tessera::JobSpec again;
  try {
    again = tessera::JobSpec::parse(persisted, tessera::JobLimits{}, *assets.store);
  } catch (const tessera::ServiceError& e) {
    std::abort();  // a job the server took could not be restarted
  }
  if (again.toJson() != persisted) std::abort();
  return 0;
}
