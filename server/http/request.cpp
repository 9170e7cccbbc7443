#include "request.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

namespace tessera {

BodyFile::~BodyFile() { std::remove(path.c_str()); }

std::string Request::header(const std::string& lowerName) const {
  for (const auto& [name, value] : headers)
    if (name == lowerName) return value;
  return "";
}

bool Request::hasHeader(const std::string& lowerName) const {
  for (const auto& h : headers)
    if (h.first == lowerName) return true;
  return false;
}

std::string Request::param(const std::string& name) const {
  auto it = query.find(name);
  return it == query.end() ? "" : it->second;
}

std::string Request::mediaType() const {
  std::string type = header("content-type");
  type = type.substr(0, type.find(';'));
  while (!type.empty() && (type.back() == ' ' || type.back() == '\t')) type.pop_back();
  while (!type.empty() && (type.front() == ' ' || type.front() == '\t')) type.erase(0, 1);
  std::transform(type.begin(), type.end(), type.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return type;
}

void Response::setHeader(const std::string& name, const std::string& value) {
  for (auto& h : headers)
    if (h.first == name) {
      h.second = value;
      return;
    }
  headers.emplace_back(name, value);
}

}  // namespace tessera
