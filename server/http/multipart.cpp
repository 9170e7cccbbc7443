#include "multipart.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <memory>

#include "service_error.h"
#include "storage/files.h"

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

using File = std::unique_ptr<FILE, int (*)(FILE*)>;

// The body file read forward through a window of at most a chunk plus what
// a search still needs.
class Window {
 public:
  explicit Window(FILE* in) : in_(in) {}
  // Makes at least `n` bytes available from the front; false at the file's end.
  bool want(size_t n) {
    while (bytes_.size() - front_ < n) {
      if (front_ > 0) {
        bytes_.erase(0, front_);
        front_ = 0;
      }
      const size_t had = bytes_.size();
      bytes_.resize(had + kChunk);
      const size_t got = std::fread(&bytes_[had], 1, kChunk, in_);
      bytes_.resize(had + got);
      if (got == 0) return false;
    }
    return true;
  }
  size_t find(const std::string& s) const {
    const size_t at = bytes_.find(s, front_);
    return at == std::string::npos ? at : at - front_;
  }
  size_t available() const { return bytes_.size() - front_; }
  const char* data() const { return bytes_.data() + front_; }
  bool startsWith(const std::string& s) { return want(s.size()) && bytes_.compare(front_, s.size(), s) == 0; }
  void consume(size_t n) { front_ += n; }

 private:
  static constexpr size_t kChunk = 1 << 20;
  FILE* in_;
  std::string bytes_;
  size_t front_ = 0;
};

void writeAll(FILE* out, const char* data, size_t n, const std::string& path) {
  if (out && n && std::fwrite(data, 1, n, out) != n)
    throw StorageError("cannot write " + path + " (an upload's part)", errno);
}

// Copies bytes up to the next `delimiter` into `out` (null: drops them); the
// window is left at the delimiter. Keeps back the bytes that could begin one.
uint64_t copyUntil(Window& in, const std::string& delimiter, FILE* out, const std::string& path) {
  uint64_t copied = 0;
  while (true) {
    const size_t at = in.find(delimiter);
    if (at != std::string::npos) {
      writeAll(out, in.data(), at, path);
      in.consume(at);
      return copied + at;
    }
    const size_t safe = in.available() >= delimiter.size() ? in.available() - delimiter.size() + 1 : 0;
    writeAll(out, in.data(), safe, path);
    in.consume(safe);
    copied += safe;
    if (!in.want(in.available() + 1)) throw badRequest("malformed multipart/form-data body: no closing boundary");
  }
}

}  // namespace

std::vector<FormFile> splitMultipartFile(const std::string& contentType, const std::string& bodyPath,
                                         const std::string& outDir, const MultipartLimits& limits) {
  const std::string boundary = parameter(contentType, "boundary");
  if (boundary.empty() || boundary.size() > 200) throw badRequest("multipart/form-data without a boundary");
  File body(std::fopen(bodyPath.c_str(), "rb"), &std::fclose);
  if (!body) throw StorageError("cannot read the upload back from " + bodyPath, errno);
  Window in(body.get());

  // The first delimiter may follow a preamble (RFC 2046 5.1.1), which is dropped.
  const std::string first = "--" + boundary, next = "\r\n--" + boundary;
  try {
    if (!in.startsWith(first)) {
      copyUntil(in, next, nullptr, "");
      in.consume(2);
    }
  } catch (const ServiceError&) {
    throw badRequest("malformed multipart/form-data body: no boundary line");
  }
  in.consume(first.size());

  std::vector<FormFile> parts;
  while (true) {
    if (in.startsWith("--")) return parts;  // the closing delimiter
    if (!in.startsWith("\r\n")) throw badRequest("malformed multipart/form-data body: a boundary line");
    in.consume(2);
    if (parts.size() == limits.maxParts)
      throw badRequest("the multipart/form-data body has more than " + std::to_string(limits.maxParts) + " parts");
    in.want(limits.maxPartHeaderBytes + 4);
    const size_t headersEnd = in.find("\r\n\r\n");
    if (headersEnd == std::string::npos || headersEnd > limits.maxPartHeaderBytes)
      throw badRequest("malformed multipart/form-data body: a part's headers (at most " +
                       std::to_string(limits.maxPartHeaderBytes) + " bytes)");
    FormFile part;
    const std::string headers(in.data(), headersEnd);
    size_t line = 0;
    while (line < headers.size()) {
      size_t eol = headers.find("\r\n", line);
      if (eol == std::string::npos) eol = headers.size();
      const std::string text = headers.substr(line, eol - line);
      const size_t colon = text.find(':');
      if (colon != std::string::npos && lower(text.substr(0, colon)) == "content-disposition") {
        part.field = parameter(text.substr(colon + 1), "name");
        part.filename = parameter(text.substr(colon + 1), "filename");
      }
      line = eol + 2;
    }
    in.consume(headersEnd + 4);
    part.path = outDir + "/part-" + std::to_string(parts.size());
    File out(std::fopen(part.path.c_str(), "wb"), &std::fclose);
    if (!out) throw StorageError("cannot write " + part.path + " (an upload's part)", errno);
    part.size = copyUntil(in, next, out.get(), part.path);
    if (std::fflush(out.get()) != 0) throw StorageError("cannot write " + part.path + " (an upload's part)", errno);
    parts.push_back(std::move(part));
    in.consume(next.size());
  }
}

}  // namespace tessera
