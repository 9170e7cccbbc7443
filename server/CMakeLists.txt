# The render service: HTTP API, scheduler, queue backends, storage.
add_subdirectory(openapi)
add_library(tessera_service STATIC
  storage/files.cpp
  storage/asset_store.cpp
  storage/validator.cpp
  jobs/job_spec.cpp
  jobs/job.cpp
  jobs/job_store.cpp
  jobs/scheduler.cpp
  queue/embedded_queue.cpp
  queue/redis_queue.cpp
  queue/local_workers.cpp
  http/api.cpp
  http/metrics.cpp
)
target_include_directories(tessera_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/worker)
target_link_libraries(tessera_service PUBLIC tessera_film tessera_proto nlohmann_json::nlohmann_json
  PkgConfig::HTTPLIB Threads::Threads tessera_openapi)

add_executable(tessera-server main.cpp)
target_link_libraries(tessera-server PRIVATE tessera_service tessera_cli_arguments)
add_dependencies(tessera-server tessera-worker web)
