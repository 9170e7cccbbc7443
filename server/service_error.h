#pragma once
// An error a client caused, with the HTTP status it maps to. Everything below
// the HTTP layer throws these; the routes turn them into
// {"error": {"code", "message"}} answers.
#include <stdexcept>
#include <string>

namespace tessera {

class ServiceError : public std::runtime_error {
 public:
  ServiceError(int status, std::string code, const std::string& message)
      : std::runtime_error(message), status_(status), code_(std::move(code)) {}
  int status() const { return status_; }
  const std::string& code() const { return code_; }

 private:
  int status_;
  std::string code_;
};

inline ServiceError badRequest(const std::string& m) { return ServiceError(400, "bad_request", m); }
inline ServiceError notFound(const std::string& m) { return ServiceError(404, "not_found", m); }
inline ServiceError tooLarge(const std::string& m) { return ServiceError(413, "too_large", m); }
inline ServiceError unprocessable(const std::string& m) { return ServiceError(422, "invalid", m); }
inline ServiceError unavailable(const std::string& m) { return ServiceError(503, "unavailable", m); }

}  // namespace tessera
