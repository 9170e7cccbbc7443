#pragma once
// Header text as OpenImageIO 2.4's Strutil parses it (parse_int, parse_float,
// parse_prefix, parse_line): the Radiance and PFM readers accept exactly the
// headers OpenImageIO's plugins accept, sizes included.
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <string_view>

namespace tessera::decode::text {

// Strutil::isspace: not C's, no vertical tab or form feed (fuzz_image_parity
// found a Radiance size line with a vertical tab that OpenImageIO refuses).
inline bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

inline void skipSpace(std::string_view& s) {
  while (!s.empty() && isSpace(s.front())) s.remove_prefix(1);
}

// Strutil::parse_prefix: after optional white space.
inline bool prefix(std::string_view& s, std::string_view p) {
  std::string_view t = s;
  skipSpace(t);
  if (t.substr(0, p.size()) != p) return false;
  s = t.substr(p.size());
  return true;
}

// Strutil::parse_char: after optional white space.
inline bool character(std::string_view& s, char c) { return prefix(s, std::string_view(&c, 1)); }

// Strutil::parse_int (Strutil::stoi, base 10): saturates at the int range.
inline bool integer(std::string_view& s, int& value) {
  std::string_view t = s;
  skipSpace(t);
  size_t at = 0;
  const bool negative = at < t.size() && t[at] == '-';
  if (at < t.size() && (t[at] == '-' || t[at] == '+')) ++at;
  const int64_t most = negative ? -int64_t(std::numeric_limits<int>::min()) : std::numeric_limits<int>::max();
  int64_t acc = 0;
  bool any = false, overflow = false;
  for (; at < t.size() && t[at] >= '0' && t[at] <= '9'; ++at) {
    if (!overflow) acc = acc * 10 + (t[at] - '0');
    any = true;
    if (acc > most) overflow = true;
  }
  if (!any) return false;
  value = overflow ? (negative ? std::numeric_limits<int>::min() : std::numeric_limits<int>::max())
                   : int(negative ? -acc : acc);
  s = t.substr(at);
  return true;
}

// Strutil::parse_float (strtof in the C locale, which this process keeps).
inline bool real(std::string_view& s, float& value) {
  std::string_view t = s;
  skipSpace(t);
  if (t.empty()) return false;
  const std::string copy(t);
  char* end = nullptr;
  const float v = std::strtof(copy.c_str(), &end);
  const size_t used = size_t(end - copy.c_str());
  if (used == 0) return false;
  value = v;
  s = t.substr(used);
  return true;
}

// Strutil::parse_line: through the first newline, or all of it.
inline std::string_view line(std::string_view& s) {
  const size_t nl = s.find('\n');
  std::string_view result;
  if (nl == std::string_view::npos || nl >= s.size() - 1) {
    result = s;
    s = {};
  } else {
    result = s.substr(0, nl + 1);
    s = s.substr(nl + 1);
  }
  return result;
}

}  // namespace tessera::decode::text
