#pragma once
// What the HTTP layer asks before it reads a request's body, and adds to
// every answer: the Host and Origin checks and the credentials (auth.h,
// origin.h), kept out of the connection code.
#include "request.h"
#include "router.h"

namespace tessera {

class Gate {
 public:
  virtual ~Gate() = default;
  // Fills req.scope and req.owner; false with `refusal` filled to refuse the
  // request (its body is not read then).
  virtual bool admit(Request& req, const Route& route, Response& refusal) const = 0;
  // Headers every answer carries (nosniff, the page's policy).
  virtual void decorate(const Request& req, Response& res) const = 0;
};

}  // namespace tessera
