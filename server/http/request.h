#pragma once
// One HTTP request and its answer as the routes see them: no HTTP library
// types, so that handlers compile without Beast.
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace tessera {

enum class Scope { None = 0, View = 1, Submit = 2, Admin = 3 };

// A request body the connection wrote to disk (RouteOptions::bodyFileDir)
// rather than to memory, so that an upload costs the server the same few
// kB whatever its size. The file goes with the last reference to it, unless
// a handler has moved it away (into an asset's folder) first.
struct BodyFile {
  explicit BodyFile(std::string p) : path(std::move(p)) {}
  ~BodyFile();
  BodyFile(const BodyFile&) = delete;
  BodyFile& operator=(const BodyFile&) = delete;
  std::string path;
  uint64_t size = 0;
};

struct Request {
  std::string method;  // upper case, as sent
  std::string target;  // as sent: path and query
  std::string path;    // percent-decoded
  std::multimap<std::string, std::string> query;  // percent-decoded
  std::vector<std::pair<std::string, std::string>> headers;  // names in lower case
  std::string body;                     // empty where bodyFile holds it
  std::shared_ptr<BodyFile> bodyFile;   // routes with a bodyFileDir, once a body arrived
  std::vector<std::string> matches;  // the route pattern's groups
  std::string clientAddress;
  Scope scope = Scope::None;  // what the credentials allow (Admin without a token file)
  std::string owner;          // who made the request ("" without a token file)

  // The first header of that name (lower case), or "".
  std::string header(const std::string& lowerName) const;
  bool hasHeader(const std::string& lowerName) const;
  bool hasParam(const std::string& name) const { return query.count(name) > 0; }
  std::string param(const std::string& name) const;
  uint64_t bodySize() const { return bodyFile ? bodyFile->size : body.size(); }
  // The media type of Content-Type, lower case, without parameters.
  std::string mediaType() const;
};

// An event stream a handler opens instead of a body: the connection sends
// `text/event-stream` and the events of job `jobId` from index `first` on.
struct EventStreamStart {
  std::string jobId;
  size_t first = 0;
};

struct Response {
  int status = 200;
  std::string contentType;
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  std::optional<EventStreamStart> stream;
  bool rangeable = false;  // GET bodies that may be asked for by one byte range
  // Non-empty: the body is this file, sent from disk through a fixed buffer
  // (downloads of assets as large as the uploads); `body` is unused.
  std::string filePath;

  void setContent(std::string bytes, std::string type) {
    body = std::move(bytes);
    contentType = std::move(type);
  }
  void setFile(std::string path, std::string type) {
    filePath = std::move(path);
    contentType = std::move(type);
  }
  void setHeader(const std::string& name, const std::string& value);
};

}  // namespace tessera
