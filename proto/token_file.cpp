#include "token_file.h"

#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

namespace tessera {

std::vector<TokenLine> parseTokenLines(const std::string& text) {
  std::vector<TokenLine> out;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream words(line.substr(0, line.find('#')));
    TokenLine t;
    std::string extra;
    words >> t.token >> t.scope >> extra;
    if (t.token.empty()) continue;
    const std::string where = "line " + std::to_string(number) + ": ";
    if (!extra.empty()) throw std::invalid_argument(where + "expected 'TOKEN [view|submit|admin]'");
    if (t.token.size() < 16) throw std::invalid_argument(where + "the token must be at least 16 characters");
    t.line = number;
    out.push_back(t);
  }
  if (out.empty()) throw std::invalid_argument("no token in it (the token must be at least 16 characters)");
  return out;
}

std::vector<TokenLine> readTokenFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument("cannot read the token file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw std::invalid_argument("cannot read the token file");
  return parseTokenLines(text);
}

}  // namespace tessera
