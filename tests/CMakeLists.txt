# Tests mirror the source folders: tests/render/foo_test.cpp tests
# worker/render/foo.cpp. Each folder is one GoogleTest binary; every TEST is
# its own ctest entry. tests/stats holds the shared statistical helpers.
#
# Labels (ctest -L): unit (GoogleTest tests that take well under a second:
# `ctest -L unit` runs in seconds), stats (the renderer's statistical and
# whole-scene tests, seconds each), cli (the offline CLI binary), e2e (real
# server processes), farm (e2e tests that start Redis), browser, contract,
# bench.
include(GoogleTest)

add_library(tessera_test_stats STATIC stats/statistics.cpp)
target_link_libraries(tessera_test_stats PUBLIC tessera_render GTest::gtest)
target_include_directories(tessera_test_stats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

set(TESSERA_TEST_ENV
  TESSERA_BIN_DIR=${CMAKE_BINARY_DIR}/bin
  TESSERA_SCENES_DIR=${TESSERA_SCENES_DIR}
  TESSERA_SOURCE_DIR=${CMAKE_SOURCE_DIR}
  TESSERA_SHARED_DATA=${CMAKE_SOURCE_DIR}/../shared/data
  TESSERA_TEST_TMP=${CMAKE_BINARY_DIR}/test-tmp
  TESSERA_PARITY_IMAGES_DIR=${CMAKE_BINARY_DIR}/parity-images)

# The images render.ImageReaderParity decodes through both readers (the
# worker's OpenImageIO, tessera-validate's own): generated, never downloaded.
add_executable(write_cmyk_jpeg images/write_cmyk_jpeg.cpp)
target_link_libraries(write_cmyk_jpeg PRIVATE JPEG::JPEG)
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/parity-images/png8_c1.png
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/images/make_parity_images.py ${CMAKE_BINARY_DIR}/parity-images
  COMMAND write_cmyk_jpeg ${CMAKE_BINARY_DIR}/parity-images
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/images/make_parity_images.py write_cmyk_jpeg
  COMMENT "Generating the image reader parity images")
add_custom_target(parity_images ALL DEPENDS ${CMAKE_BINARY_DIR}/parity-images/png8_c1.png)

# tessera_test_folder(folder [LABEL label] [STATS regex]): every test of the
# folder gets LABEL (default unit), those whose ctest name matches STATS the
# label stats instead.
function(tessera_test_folder folder)
  cmake_parse_arguments(ARG "" "LABEL;STATS" "" ${ARGN})
  if(NOT ARG_LABEL)
    set(ARG_LABEL unit)
  endif()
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
  # from a file ctest includes after the discovered tests (${target}_TESTS),
  # with the labels (which test is which is known only after discovery).
  set(env_file ${CMAKE_CURRENT_BINARY_DIR}/${target}_env.cmake)
  # (ctest adds to a test's LABELS rather than replacing them: one call each.)
  if(NOT ARG_STATS)
    set(ARG_STATS "^$")
  endif()
  file(WRITE ${env_file} "if(${target}_TESTS)
  set_tests_properties(\${${target}_TESTS} PROPERTIES ENVIRONMENT \"${TESSERA_TEST_ENV}\")
  foreach(test IN LISTS ${target}_TESTS)
    if(test MATCHES \"${ARG_STATS}\")
      set_tests_properties(\${test} PROPERTIES LABELS stats)
    else()
      set_tests_properties(\${test} PROPERTIES LABELS ${ARG_LABEL})
    endif()
  endforeach()
endif()
")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${env_file})
endfunction()

# The statistical tests (chi-square, furnace, strategy agreement), the scene
# suites and the loader over ../shared/data: seconds each, minutes together.
tessera_test_folder(render STATS
  "^render[.](Suite|Cases/|GltfLoaderOutsideData|Brdfs/|PhongEnergy[.]|Probes/EnvironmentSampling|Probes/CompensatedTableChi2|Modes/|SphericalTriangleSampling|Exponents/|TechniqueAllocation|LightTree|Strateg|Samplers/|SobolSampler|MisCompensationRender|PathWave|TargetErrorRender[.]Stopping|Samplers/ErrorEstimate)")
# tessera-validate's decoders beside the OpenImageIO module (image_reader_parity_test).
target_link_libraries(render_tests PRIVATE tessera_image_decoders nlohmann_json::nlohmann_json)
add_dependencies(render_tests parity_images tessera-validate)
# The eight-lane (AVX2) twins of the lane kernels, in a file of their own
# compiled for AVX2 (never FMA): the tests call it only on hosts with AVX2.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  add_library(render_lanes_avx2 OBJECT render/lanes_avx2.cpp)
  target_compile_options(render_lanes_avx2 PRIVATE -mavx2 -mno-avx512f)
  target_include_directories(render_lanes_avx2 PRIVATE ${CMAKE_SOURCE_DIR}/worker)
  target_sources(render_tests PRIVATE $<TARGET_OBJECTS:render_lanes_avx2>)
  target_compile_definitions(render_tests PRIVATE TESSERA_AVX2_LANE_TESTS=1)
  # Every weak (inline, template) symbol the AVX2 object defines must be in
  # the avx2 namespace: any other could replace the baseline build's copy
  # at link time and run AVX2 instructions on a host without them.
  add_test(NAME render.LanesAvx2ObjectDefinesNoSharedInlineSymbol
    COMMAND sh -c "nm -C --defined-only \"$1\" | awk '$2 ~ /^[WwVuT]$/' | grep -v 'tessera::avx2::\\|tessera::lane_test::transcendentalsInEightLanes' | grep . && exit 1; exit 0"
            nm-check $<TARGET_OBJECTS:render_lanes_avx2>)
  set_tests_properties(render.LanesAvx2ObjectDefinesNoSharedInlineSymbol PROPERTIES LABELS unit)
  # The same for the render core's own AVX2 object (the Phong vertex kernel),
  # which every binary links: everything it defines is in tessera::avx2.
  add_test(NAME render.RenderCoreAvx2ObjectDefinesOnlyAvx2Symbols
    COMMAND sh -c "nm -C --defined-only \"$1\" | awk '$2 ~ /^[WwVuT]$/' | grep -v 'tessera::avx2::' | grep . && exit 1 || nm -C --defined-only \"$1\" | grep -q 'tessera::avx2::shadePhongVerticesInEightLanes'"
            nm-check $<TARGET_OBJECTS:tessera_render_avx2>)
  set_tests_properties(render.RenderCoreAvx2ObjectDefinesOnlyAvx2Symbols PROPERTIES LABELS unit)
endif()
tessera_test_folder(cli LABEL cli)
tessera_test_folder(service)
target_link_libraries(service_tests PRIVATE tessera_worker_service)
tessera_test_folder(proto)
target_link_libraries(proto_tests PRIVATE tessera_proto)
# The server's core (scheduler, job specs, job states) without a server
# process: the scheduler against tests/server/fake_work_queue.h.
tessera_test_folder(server)
target_link_libraries(server_tests PRIVATE tessera_service)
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
  # Those that start Redis (through tessera_farm.py) are the farm's too.
  file(READ ${test_file} test_text)
  set(labels e2e)
  if(test_text MATCHES "import tessera_farm")
    list(APPEND labels farm)
  endif()
  add_test(NAME e2e.${test_name}
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/e2e)
  # Alone: they time leases and kill processes, and must not share the CPUs.
  set_tests_properties(e2e.${test_name} PROPERTIES ENVIRONMENT "${TESSERA_TEST_ENV}" TIMEOUT 600 RUN_SERIAL TRUE
                       LABELS "${labels}")
endforeach()

# The page in a real browser (Debian chromium + npm playwright-core, installed
# by `make test` into tests/browser/node_modules).
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE AND EXISTS /usr/bin/chromium AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/browser/node_modules/playwright-core)
  add_test(NAME browser.page COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/browser/page_test.mjs)
  set_tests_properties(browser.page PROPERTIES ENVIRONMENT "${TESSERA_TEST_ENV}" TIMEOUT 300 RUN_SERIAL TRUE
                       LABELS browser)
else()
  message(WARNING "browser test disabled: needs node, /usr/bin/chromium and tests/browser/node_modules (make test installs them)")
endif()

# The speed-against-accuracy harness in its quick mode (tiny sizes, Debian's
# python3 with numpy and matplotlib): it fails on non-finite samples, light
# inside the closed box, or a non-black bsdf image of the delta-light scene.
add_test(NAME bench.accuracy_quick
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/bench/accuracy/run_suite.py --build ${CMAKE_BINARY_DIR}
          --out ${CMAKE_BINARY_DIR}/test-tmp/accuracy-quick --quick --no-venv)
set_tests_properties(bench.accuracy_quick PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE LABELS bench)

# The OpenAPI contract (tests/contract): Schemathesis against a real server,
# in tests/contract/.venv (pinned; `make test` creates it with
# tests/contract/setup_venv.sh), and docs/api.md against the document.
set(CONTRACT_VENV ${CMAKE_CURRENT_SOURCE_DIR}/contract/.venv)
if(EXISTS ${CONTRACT_VENV}/bin/schemathesis)
  add_test(NAME contract.schemathesis
    COMMAND ${CONTRACT_VENV}/bin/python -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/contract/test_schemathesis.py
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/contract)
  set_tests_properties(contract.schemathesis PROPERTIES
    ENVIRONMENT "${TESSERA_TEST_ENV};PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}/e2e" TIMEOUT 600 RUN_SERIAL TRUE
    LABELS contract)
else()
  message(WARNING "contract test disabled: needs tests/contract/.venv (make test, or tests/contract/setup_venv.sh)")
endif()
add_test(NAME contract.api_doc
  COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/contract/test_api_doc.py
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/contract)
set_tests_properties(contract.api_doc PROPERTIES ENVIRONMENT "${TESSERA_TEST_ENV}" TIMEOUT 60 LABELS contract)
