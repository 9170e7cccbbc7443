#include "job_owners.h"

#include <fstream>
#include <sstream>

#include "storage/files.h"

namespace tessera {

JobOwners::JobOwners(const std::string& dataDir) : path_(dataDir + "/http/job-owners") {
  std::ifstream in(path_);
  std::string job, owner;
  while (in >> job >> owner) owners_[job] = owner;
}

void JobOwners::set(const std::string& job, const std::string& owner) {
  if (owner.empty()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  owners_[job] = owner;
  makeDirectories(path_.substr(0, path_.rfind('/')));
  std::ofstream out(path_, std::ios::app);
  out << job << " " << owner << "\n";
}

std::string JobOwners::owner(const std::string& job) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = owners_.find(job);
  return it == owners_.end() ? "" : it->second;
}

}  // namespace tessera
