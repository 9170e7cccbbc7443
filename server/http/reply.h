#pragma once
// JSON answers of CONTRACT "REST API": {"error": {"code", "message"}}.
#include <string>

#include <nlohmann/json.hpp>

#include "request.h"

namespace tessera {

void sendJson(Response& res, int status, const nlohmann::json& body);
void sendError(Response& res, int status, const std::string& code, const std::string& message);

}  // namespace tessera
