#include "arguments.h"

#include <cmath>
#include <cstdlib>

#include "render/errors.h"

namespace tessera {

Arguments::Arguments(int argc, char** argv, int first, const std::set<std::string>& valued,
                     const std::set<std::string>& flags) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a.size() > 1 && a[0] == '-' && !(a.size() > 1 && (std::isdigit((unsigned char)a[1]) || a[1] == '.'))) {
      std::string value;
      bool inlineValue = false;
      const size_t eq = a.find('=');
      if (a.rfind("--", 0) == 0 && eq != std::string::npos) {
        value = a.substr(eq + 1);
        a = a.substr(0, eq);
        inlineValue = true;
      }
      if (flags.count(a)) {
        if (inlineValue) throw InputError("command line", a + " takes no value");
        flagsSet_.insert(a);
      } else if (valued.count(a)) {
        if (!inlineValue) {
          if (i + 1 >= argc) throw InputError("command line", a + " needs a value");
          value = argv[++i];
        }
        values_[a] = value;
      } else {
        throw InputError("command line", "unknown option " + a);
      }
    } else {
      positional_.push_back(a);
    }
  }
}

bool Arguments::has(const std::string& name) const { return flagsSet_.count(name) || values_.count(name); }

std::optional<std::string> Arguments::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::string Arguments::get(const std::string& name, const std::string& fallback) const {
  auto v = get(name);
  return v ? *v : fallback;
}

long long Arguments::getInt(const std::string& name, long long fallback, long long lo, long long hi) const {
  auto v = get(name);
  if (!v) return fallback;
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v->c_str(), &end, 10);
  if (v->empty() || *end != '\0' || errno == ERANGE)
    throw InputError("command line", name + " expects an integer, got '" + *v + "'");
  if (x < lo || x > hi)
    throw InputError("command line", name + " must be between " + std::to_string(lo) + " and " + std::to_string(hi));
  return x;
}

double Arguments::getReal(const std::string& name, double fallback) const {
  auto v = get(name);
  if (!v) return fallback;
  char* end = nullptr;
  const double x = std::strtod(v->c_str(), &end);
  if (v->empty() || *end != '\0' || !std::isfinite(x))
    throw InputError("command line", name + " expects a finite number, got '" + *v + "'");
  return x;
}

}  // namespace tessera
