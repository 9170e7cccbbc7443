# Fuzz targets, one file each (docs/testing.md "Fuzzing"). With TESSERA_FUZZ
# (clang, its own build folder: make fuzz, make fuzz-smoke) they are libFuzzer
# binaries; in the normal build each is a replay binary that ctest runs over
# the seed corpus and the regressions, so `make test` keeps checking every
# crash ever found.
set(TESSERA_FUZZ_TARGETS fuzz_gltf_loader fuzz_probe_reader fuzz_image_parity fuzz_job_spec fuzz_pipe_framing
    fuzz_redis_wire fuzz_http_request)

if(TESSERA_FUZZ)
  # The server code the targets need, without the rest of tessera_service
  # (its routes and event loop are most of its build time).
  set(server ${CMAKE_SOURCE_DIR}/server)
  add_library(tessera_fuzz_server STATIC
    ${server}/storage/declared_size.cpp ${server}/storage/asset_store.cpp ${server}/storage/files.cpp
    ${server}/storage/validator.cpp ${server}/jobs/job_spec.cpp ${server}/http/request_head.cpp
    ${server}/http/url.cpp ${server}/http/range.cpp ${server}/http/origin.cpp ${server}/http/guard.cpp
    ${server}/http/auth.cpp ${server}/http/reply.cpp ${server}/http/request.cpp ${server}/http/router.cpp)
  target_include_directories(tessera_fuzz_server PUBLIC ${server} ${CMAKE_SOURCE_DIR}/worker)
  target_link_libraries(tessera_fuzz_server PUBLIC tessera_proto nlohmann_json::nlohmann_json Boost::headers Threads::Threads)
  set(TESSERA_FUZZ_SERVER tessera_fuzz_server)
  set(suffix "")
else()
  set(TESSERA_FUZZ_SERVER tessera_service)
  # The image parity target replays the probe fuzzer's seeds as well.
  set(TESSERA_FUZZ_EXTRA_SEEDS_fuzz_image_parity ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_probe_reader
      ${CMAKE_CURRENT_SOURCE_DIR}/regressions/fuzz_probe_reader)
  set(suffix _replay)
endif()

add_custom_target(fuzzers)
foreach(target ${TESSERA_FUZZ_TARGETS})
  if(TESSERA_FUZZ)
    add_executable(${target} ${target}.cpp)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzzers ${target})
    set(exe ${target})
  else()
    set(exe ${target}_replay)
    add_executable(${exe} ${target}.cpp replay_main.cpp)
    add_test(NAME fuzz.${target} COMMAND ${exe} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}
             ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target} ${TESSERA_FUZZ_EXTRA_SEEDS_${target}})
    set_tests_properties(fuzz.${target} PROPERTIES TIMEOUT 300)
  endif()
endforeach()

# What each target parses, and nothing more to build.
# The loader and the probe reader as tessera-validate runs them: the scene
# without its BVH, images through the builtin decoders (worker/render/decode/),
# no Embree, no OpenImageIO. fuzz_image_parity holds those decoders to the
# worker's OpenImageIO.
target_link_libraries(fuzz_gltf_loader${suffix} PRIVATE tessera_scene)
target_link_libraries(fuzz_probe_reader${suffix} PRIVATE tessera_scene ${TESSERA_FUZZ_SERVER})
set_target_properties(fuzz_gltf_loader${suffix} fuzz_probe_reader${suffix} PROPERTIES TESSERA_BUILTIN_IMAGE_READER ON)
target_link_libraries(fuzz_image_parity${suffix} PRIVATE tessera_render tessera_image_decoders ${TESSERA_FUZZ_SERVER})
target_link_libraries(fuzz_job_spec${suffix} PRIVATE ${TESSERA_FUZZ_SERVER})
target_link_libraries(fuzz_pipe_framing${suffix} PRIVATE tessera_proto)
target_link_libraries(fuzz_redis_wire${suffix} PRIVATE tessera_proto)
target_link_libraries(fuzz_http_request${suffix} PRIVATE ${TESSERA_FUZZ_SERVER})
