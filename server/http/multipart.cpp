#include "multipart.h"

#include <algorithm>
#include <cctype>

#include "service_error.h"

namespace tessera {

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

// The value of `name=` in a header's parameters ("form-data; name=\"a\"; filename=b").
std::string parameter(const std::string& header, const std::string& name) {
  const std::string low = lower(header);
  size_t pos = 0;
  while ((pos = low.find(name + "=", pos)) != std::string::npos) {
    const bool atStart = pos == 0 || low[pos - 1] == ';' || low[pos - 1] == ' ' || low[pos - 1] == '\t';
    pos += name.size() + 1;
    if (!atStart) continue;
    if (pos < header.size() && header[pos] == '"') {
      std::string value;
      for (size_t i = pos + 1; i < header.size() && header[i] != '"'; ++i) {
        if (header[i] == '\\' && i + 1 < header.size()) ++i;
        value += header[i];
      }
      return value;
    }
    const size_t end = header.find(';', pos);
    std::string value = header.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.pop_back();
    return value;
  }
  return "";
}

}  // namespace

std::vector<FormPart> parseMultipart(const std::string& contentType, const std::string& body) {
  const std::string boundary = parameter(contentType, "boundary");
  if (boundary.empty() || boundary.size() > 200) throw badRequest("multipart/form-data without a boundary");
  const std::string delimiter = "--" + boundary;
  size_t pos = body.find(delimiter);
  if (pos == std::string::npos) throw badRequest("malformed multipart/form-data body: no boundary line");
  std::vector<FormPart> parts;
  while (true) {
    pos += delimiter.size();
    if (body.compare(pos, 2, "--") == 0) return parts;  // the closing delimiter
    if (body.compare(pos, 2, "\r\n") != 0) throw badRequest("malformed multipart/form-data body: a boundary line");
    pos += 2;
    const size_t headersEnd = body.find("\r\n\r\n", pos);
    if (headersEnd == std::string::npos) throw badRequest("malformed multipart/form-data body: a part's headers");
    FormPart part;
    size_t line = pos;
    while (line < headersEnd) {
      size_t eol = body.find("\r\n", line);
      if (eol == std::string::npos || eol > headersEnd) eol = headersEnd;
      const std::string text = body.substr(line, eol - line);
      const size_t colon = text.find(':');
      if (colon != std::string::npos && lower(text.substr(0, colon)) == "content-disposition") {
        part.field = parameter(text.substr(colon + 1), "name");
        part.filename = parameter(text.substr(colon + 1), "filename");
      }
      line = eol + 2;
    }
    const size_t contentStart = headersEnd + 4;
    const size_t next = body.find("\r\n" + delimiter, contentStart);
    if (next == std::string::npos) throw badRequest("malformed multipart/form-data body: no closing boundary");
    part.content = body.substr(contentStart, next - contentStart);
    parts.push_back(std::move(part));
    pos = next + 2;
  }
}

}  // namespace tessera
