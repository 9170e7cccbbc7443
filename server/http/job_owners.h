#pragma once
// Who submitted which job (a token's owner name from auth.h), so that a
// `submit` token cancels its own jobs only. Kept beside the jobs in
// DATA/http/job-owners (a line "JOB OWNER" each, appended).
#include <map>
#include <mutex>
#include <string>

namespace tessera {

class JobOwners {
 public:
  explicit JobOwners(const std::string& dataDir);
  void set(const std::string& job, const std::string& owner);
  std::string owner(const std::string& job) const;  // "" if not known

 private:
  std::string path_;
  mutable std::mutex mutex_;
  std::map<std::string, std::string> owners_;
};

}  // namespace tessera
