#pragma once
// Which queue a farm worker joins when its command line names none: the one
// the server runs, as GET /api/v1/workers says, so that a render host needs
// only the server's address (and its token).
#include <string>

#include "server_get.h"

namespace tessera {

// Waits up to `patienceSeconds` for the server to answer (it may start after
// its workers). Throws ConfigurationError, saying what to do, when it never
// answers, refuses the token, runs the embedded queue (whose workers it
// starts itself) or does not say where its queue is.
std::string queueOfServer(const ServerAddress& server, const std::string& token, double patienceSeconds = 30.0);

// The server's queue URL as this host reaches it: a loopback Redis host
// (Redis beside the server) becomes `serverHost`; any other URL is returned
// as it is.
std::string queueUrlSeenFrom(const std::string& queueUrl, const std::string& serverHost);

}  // namespace tessera
