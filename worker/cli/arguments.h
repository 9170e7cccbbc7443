#pragma once
// A small command-line parser: "--name value" options, "--flag" switches and
// positional arguments. Errors are InputError("command line", ...) -> exit 2.
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace tessera {

class Arguments {
 public:
  // `valued`: options that take a value; `flags`: switches without one.
  Arguments(int argc, char** argv, int first, const std::set<std::string>& valued, const std::set<std::string>& flags);

  const std::vector<std::string>& positional() const { return positional_; }
  bool has(const std::string& name) const;
  std::optional<std::string> get(const std::string& name) const;
  std::string get(const std::string& name, const std::string& fallback) const;
  long long getInt(const std::string& name, long long fallback, long long lo, long long hi) const;
  double getReal(const std::string& name, double fallback) const;

 private:
  std::map<std::string, std::string> values_;
  std::set<std::string> flagsSet_;
  std::vector<std::string> positional_;
};

}  // namespace tessera
