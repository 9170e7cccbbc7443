#pragma once
// The token file of the server, the worker and the CLI: one token a line,
// optionally followed by its scope (view, submit or admin; the server's
// business), blank lines and `#` comments ignored. A token is at least 16
// characters. A worker or the CLI uses the file's first token, so the
// server's own file serves them too.
#include <string>
#include <vector>

namespace tessera {

struct TokenLine {
  std::string token, scope;  // scope "" where the line names none
  int line = 0;
};

// Throws std::invalid_argument naming the line at fault.
std::vector<TokenLine> parseTokenLines(const std::string& text);
// Reads and parses the file (pipes too: `<(...)`, /dev/stdin); throws
// std::invalid_argument if it cannot be read or holds no token.
std::vector<TokenLine> readTokenFile(const std::string& path);

}  // namespace tessera
