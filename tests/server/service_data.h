#pragma once
// A server's data folder for one test: a fresh directory under
// $TESSERA_TEST_TMP, an AssetStore (the real one, its validator the built
// tessera-worker) holding the Cornell box, and a JobStore on it.
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "jobs/job_store.h"
#include "storage/asset_store.h"
#include "storage/files.h"

namespace tessera {

inline std::string envOr(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

struct ServiceData {
  std::string dir;
  std::unique_ptr<AssetStore> assets;
  std::unique_ptr<JobStore> store;
  std::string scene;  // the Cornell box's id

  ServiceData() {
    const testing::TestInfo* test = testing::UnitTest::GetInstance()->current_test_info();
    dir = envOr("TESSERA_TEST_TMP", std::filesystem::temp_directory_path().string()) + "/server/" +
          test->test_suite_name() + "." + test->name();
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    ValidatorOptions validator;
    validator.validatorBinary = envOr("TESSERA_BIN_DIR", "bin") + "/tessera-validate";
    assets = std::make_unique<AssetStore>(dir, validator);
    // An upload as the HTTP layer leaves it: a file in the store's upload folder.
    const std::string cornell = envOr("TESSERA_SCENES_DIR", "scenes") + "/cornell.glb";
    const std::string upload = assets->uploadDir() + "/cornell.glb";
    std::filesystem::create_directories(assets->uploadDir());
    std::filesystem::copy_file(cornell, upload);
    scene = assets->putScene({{"scene.glb", upload, std::filesystem::file_size(upload)}}).id;
    store = std::make_unique<JobStore>(dir);
  }
};

}  // namespace tessera
