#pragma once
// Jobs on disk under DATA/jobs/<id>/: spec.json (as accepted), state.json and
// checkpoint.bin (the film and per-tile pass counts, written at pass
// boundaries), image.exr once done. Every write is atomic (write, fsync,
// rename), so a SIGKILL leaves the previous checkpoint intact.
#include <string>
#include <vector>

#include "job.h"

namespace tessera {

class JobStore {
 public:
  explicit JobStore(std::string dataDir);

  void saveSpec(const Job& job);
  void saveState(const Job& job);       // state.json
  void saveCheckpoint(const Job& job);  // checkpoint.bin, then state.json
  void saveFinalImage(const Job& job);  // image.exr
  std::string finalImagePath(const std::string& jobId) const;
  std::string scratchPath(const std::string& jobId, const std::string& name) const;

  struct Stored {
    std::string id;
    nlohmann::json spec, state;
    bool hasCheckpoint = false;
    std::vector<double> sum, sumSq;
    std::vector<uint32_t> counts, tilePasses;
    uint64_t nonFinite = 0;
  };
  std::vector<Stored> loadAll() const;

 private:
  std::string dir(const std::string& jobId) const { return dataDir_ + "/jobs/" + jobId; }
  std::string dataDir_;
};

}  // namespace tessera
