#pragma once
// Request targets: the percent-decoded path and query parameters.
#include <map>
#include <string>

namespace tessera {

// "%41" -> "A"; with `plusIsSpace` (query strings) "+" -> " ". A malformed
// escape is kept as it is.
std::string percentDecode(const std::string& s, bool plusIsSpace);
// "/a%20b?x=1&y" -> path "/a b", query {x: 1, y: ""}.
void splitTarget(const std::string& target, std::string& path, std::multimap<std::string, std::string>& query);

}  // namespace tessera
