#include "url.h"

namespace tessera {

namespace {
int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
}  // namespace

std::string percentDecode(const std::string& s, bool plusIsSpace) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && hexValue(s[i + 1]) >= 0 && hexValue(s[i + 2]) >= 0) {
      out += char(hexValue(s[i + 1]) * 16 + hexValue(s[i + 2]));
      i += 2;
    } else if (plusIsSpace && s[i] == '+') {
      out += ' ';
    } else {
      out += s[i];
    }
  }
  return out;
}

void splitTarget(const std::string& target, std::string& path, std::multimap<std::string, std::string>& query) {
  const size_t q = target.find('?');
  path = percentDecode(target.substr(0, q), false);
  if (q == std::string::npos) return;
  const std::string qs = target.substr(q + 1);
  size_t start = 0;
  while (start <= qs.size()) {
    size_t end = qs.find('&', start);
    if (end == std::string::npos) end = qs.size();
    const std::string pair = qs.substr(start, end - start);
    if (!pair.empty()) {
      const size_t eq = pair.find('=');
      query.emplace(percentDecode(pair.substr(0, eq), true),
                    eq == std::string::npos ? "" : percentDecode(pair.substr(eq + 1), true));
    }
    start = end + 1;
  }
}

}  // namespace tessera
