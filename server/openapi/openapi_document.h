#pragma once
// The OpenAPI 3.1 document of the REST API (docs/openapi.yaml), as JSON,
// embedded at build time by embed_openapi.py.
#include <string_view>

namespace tessera {

std::string_view openApiDocument();

}  // namespace tessera
