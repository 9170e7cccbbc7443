# The render service: HTTP API, scheduler, queue backends, storage.
add_subdirectory(openapi)
add_library(tessera_service STATIC
  storage/files.cpp
  storage/asset_store.cpp
  storage/validator.cpp
  storage/declared_size.cpp
  jobs/job_spec.cpp
  jobs/job.cpp
  jobs/job_state.cpp
  jobs/job_images.cpp
  jobs/job_store.cpp
  jobs/progress_codec.cpp
  jobs/scheduler.cpp
  jobs/retention.cpp
  jobs/job_clock.cpp
  queue/embedded_queue.cpp
  queue/redis_queue.cpp
  queue/local_workers.cpp
  http/api.cpp
  http/routes/route_kit.cpp
  http/routes/meta_routes.cpp
  http/routes/session_routes.cpp
  http/routes/asset_routes.cpp
  http/routes/job_routes.cpp
  http/routes/event_routes.cpp
  http/routes/worker_routes.cpp
  http/routes/page_routes.cpp
  http/auth.cpp
  http/connection.cpp
  http/file_window.cpp
  http/guard.cpp
  http/http_server.cpp
  http/job_owners.cpp
  http/json_views.cpp
  http/metrics.cpp
  http/multipart.cpp
  http/origin.cpp
  http/quotas.cpp
  http/range.cpp
  http/reply.cpp
  http/request.cpp
  http/request_head.cpp
  http/router.cpp
  http/sse.cpp
  http/url.cpp
)
target_include_directories(tessera_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/worker)
target_link_libraries(tessera_service PUBLIC tessera_film tessera_proto nlohmann_json::nlohmann_json
  Boost::headers Threads::Threads tessera_openapi)

add_executable(tessera-server main.cpp)
target_link_libraries(tessera-server PRIVATE tessera_service tessera_cli_arguments)
add_dependencies(tessera-server tessera-worker web)
