# Tests mirror the source folders: tests/render/foo_test.cpp tests
# worker/render/foo.cpp. Each folder is one GoogleTest binary; every TEST is
# its own ctest entry. tests/stats holds the shared statistical helpers.
include(GoogleTest)

add_library(tessera_test_stats STATIC stats/statistics.cpp)
target_link_libraries(tessera_test_stats PUBLIC tessera_render GTest::gtest)
target_include_directories(tessera_test_stats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

set(TESSERA_TEST_ENV
  TESSERA_BIN_DIR=${CMAKE_BINARY_DIR}/bin
  TESSERA_SCENES_DIR=${TESSERA_SCENES_DIR}
  TESSERA_SOURCE_DIR=${CMAKE_SOURCE_DIR}
  TESSERA_SHARED_DATA=${CMAKE_SOURCE_DIR}/../shared/data
  TESSERA_TEST_TMP=${CMAKE_BINARY_DIR}/test-tmp)

function(tessera_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  set(target ${folder}_tests)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE tessera_test_stats GTest::gtest_main)
  add_dependencies(${target} scenes tessera-worker)
  gtest_discover_tests(${target} TEST_PREFIX "${folder}." DISCOVERY_TIMEOUT 60)
  # ENVIRONMENT is a list, and gtest_discover_tests splits its PROPERTIES on
  # ';' (only the first variable would arrive). Set it after discovery instead,
  # from a file ctest includes after the discovered tests (${target}_TESTS).
  set(env_file ${CMAKE_CURRENT_BINARY_DIR}/${target}_env.cmake)
  file(WRITE ${env_file} "if(${target}_TESTS)\n  set_tests_properties(\${${target}_TESTS} PROPERTIES ENVIRONMENT \"${TESSERA_TEST_ENV}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${env_file})
endfunction()

tessera_test_folder(render)
tessera_test_folder(cli)
tessera_test_folder(service)
target_link_libraries(service_tests PRIVATE tessera_worker_service)
tessera_test_folder(proto)
target_link_libraries(proto_tests PRIVATE tessera_proto)
# The CLI tests read the worker's EXRs through OpenImageIO themselves.
target_link_libraries(cli_tests PRIVATE PkgConfig::OIIO)

# The fuzz targets' seeds and regressions, replayed (tests/fuzz).
if(NOT TESSERA_FUZZ)
  add_subdirectory(fuzz)
endif()

# End-to-end tests (pytest): real tessera-server and worker processes over
# real HTTP on loopback. One ctest entry per test file.
file(GLOB E2E_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_*.py)
foreach(test_file ${E2E_TESTS})
  get_filename_component(test_name ${test_file} NAME_WE)
  add_test(NAME e2e.${test_name}
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/e2e)
  # Alone: they time leases and kill processes, and must not share the CPUs.
  set_tests_properties(e2e.${test_name} PROPERTIES ENVIRONMENT "${TESSERA_TEST_ENV}" TIMEOUT 600 RUN_SERIAL TRUE)
endforeach()

# The page in a real browser (Debian chromium + npm playwright-core, installed
# by `make test` into tests/browser/node_modules).
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE AND EXISTS /usr/bin/chromium AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/browser/node_modules/playwright-core)
  add_test(NAME browser.page COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/browser/page_test.mjs)
  set_tests_properties(browser.page PROPERTIES ENVIRONMENT "${TESSERA_TEST_ENV}" TIMEOUT 300 RUN_SERIAL TRUE)
else()
  message(WARNING "browser test disabled: needs node, /usr/bin/chromium and tests/browser/node_modules (make test installs them)")
endif()

# The speed-against-accuracy harness in its quick mode (tiny sizes, Debian's
# python3 with numpy and matplotlib): it fails on non-finite samples, light
# inside the closed box, or a non-black bsdf image of the delta-light scene.
add_test(NAME bench.accuracy_quick
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/bench/accuracy/run_suite.py --build ${CMAKE_BINARY_DIR}
          --out ${CMAKE_BINARY_DIR}/test-tmp/accuracy-quick --quick --no-venv)
set_tests_properties(bench.accuracy_quick PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)

# The OpenAPI contract (tests/contract): Schemathesis against a real server,
# in tests/contract/.venv (pinned; `make test` creates it with
# tests/contract/setup_venv.sh), and docs/api.md against the document.
set(CONTRACT_VENV ${CMAKE_CURRENT_SOURCE_DIR}/contract/.venv)
if(EXISTS ${CONTRACT_VENV}/bin/schemathesis)
  add_test(NAME contract.schemathesis
    COMMAND ${CONTRACT_VENV}/bin/python -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/contract/test_schemathesis.py
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/contract)
  set_tests_properties(contract.schemathesis PROPERTIES
    ENVIRONMENT "${TESSERA_TEST_ENV};PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}/e2e" TIMEOUT 600 RUN_SERIAL TRUE)
else()
  message(WARNING "contract test disabled: needs tests/contract/.venv (make test, or tests/contract/setup_venv.sh)")
endif()
add_test(NAME contract.api_doc
  COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/contract/test_api_doc.py
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/contract)
set_tests_properties(contract.api_doc PROPERTIES ENVIRONMENT "${TESSERA_TEST_ENV}" TIMEOUT 60)
