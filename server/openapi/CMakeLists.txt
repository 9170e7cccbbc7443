# The API's OpenAPI document (docs/openapi.yaml), as JSON in BUILD/openapi.json
# and embedded in the server, which answers GET /api/v1/openapi.json with it.
set(OPENAPI_SOURCE ${CMAKE_SOURCE_DIR}/docs/openapi.yaml)
set(OPENAPI_JSON ${CMAKE_BINARY_DIR}/openapi.json)
set(OPENAPI_CPP ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp)
add_custom_command(
  OUTPUT ${OPENAPI_JSON} ${OPENAPI_CPP}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/embed_openapi.py ${OPENAPI_SOURCE} ${OPENAPI_JSON} ${OPENAPI_CPP}
  DEPENDS ${OPENAPI_SOURCE} ${CMAKE_CURRENT_SOURCE_DIR}/embed_openapi.py
  COMMENT "Embedding docs/openapi.yaml")
add_library(tessera_openapi STATIC ${OPENAPI_CPP})
target_include_directories(tessera_openapi PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
