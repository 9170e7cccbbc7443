#pragma once
// A GET to the server a worker serves, with its bearer token: the asset
// cache's downloads and checks, and the question which queue to join.
#include <httplib.h>

#include <string>

namespace tessera {

httplib::Result serverGet(const std::string& serverUrl, const std::string& token, const std::string& path,
                          int connectSeconds, int readSeconds);
// ConfigurationError if the answer says the server refuses the token: a
// worker that went on would fail every job it touched.
void requireTokenAccepted(const std::string& serverUrl, const httplib::Result& res);

}  // namespace tessera
