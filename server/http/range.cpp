#include "range.h"

#include <cctype>

namespace tessera {

namespace {
bool parseNumber(const std::string& s, size_t& out) {
  if (s.empty() || s.size() > 18) return false;
  out = 0;
  for (char c : s) {
    if (!std::isdigit((unsigned char)c)) return false;
    out = out * 10 + size_t(c - '0');
  }
  return true;
}
}  // namespace

RangeKind parseRange(const std::string& header, size_t size, ByteRange& out) {
  const std::string prefix = "bytes=";
  if (header.compare(0, prefix.size(), prefix) != 0) return RangeKind::Whole;  // none, or another unit
  std::string spec = header.substr(prefix.size());
  while (!spec.empty() && spec.back() == ' ') spec.pop_back();
  if (spec.find(',') != std::string::npos) return RangeKind::Whole;  // several ranges: the whole body, once
  const size_t dash = spec.find('-');
  if (dash == std::string::npos) return RangeKind::Whole;
  const std::string a = spec.substr(0, dash), b = spec.substr(dash + 1);
  size_t first = 0, last = 0;
  if (a.empty()) {  // the last b bytes
    size_t n = 0;
    if (!parseNumber(b, n)) return RangeKind::Whole;
    if (n == 0 || size == 0) return RangeKind::Unsatisfiable;
    first = n >= size ? 0 : size - n;
    last = size - 1;
  } else {
    if (!parseNumber(a, first)) return RangeKind::Whole;
    if (b.empty()) last = size == 0 ? 0 : size - 1;
    else if (!parseNumber(b, last) || last < first) return RangeKind::Whole;
    if (first >= size) return RangeKind::Unsatisfiable;
    if (last >= size) last = size - 1;
  }
  out = {first, last};
  return RangeKind::One;
}

}  // namespace tessera
