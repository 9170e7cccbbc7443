#pragma once
// The Gate of the API: Host and Origin checks, the JSON media type, the
// credentials and their scope; the security headers of every answer.
#include <string>
#include <vector>

#include "auth.h"
#include "gate.h"

namespace tessera {

class ApiGate : public Gate {
 public:
  ApiGate(const Credentials& credentials, std::vector<std::string> publicHosts)
      : credentials_(credentials), publicHosts_(std::move(publicHosts)) {}
  bool admit(Request& req, const Route& route, Response& refusal) const override;
  void decorate(const Request& req, Response& res) const override;

 private:
  const Credentials& credentials_;
  std::vector<std::string> publicHosts_;
};

}  // namespace tessera
