#pragma once
// multipart/form-data bodies (RFC 7578): the parts with their field and file
// names. Malformed bodies throw ServiceError 400.
#include <string>
#include <vector>

namespace tessera {

struct FormPart {
  std::string field, filename, content;
};

// `contentType`: the request's Content-Type header (with its boundary).
std::vector<FormPart> parseMultipart(const std::string& contentType, const std::string& body);

}  // namespace tessera
