cmake_minimum_required(VERSION 3.20)
project(Tessera VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# sqrt and friends inline without the errno branch; nothing here reads errno after maths.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno>)
# No fused multiply-adds the source did not write: where the target has FMA
# (aarch64, -march=x86-64-v3) contraction depends on inlining, which differs
# between binaries, and the same sample must give the same bits everywhere.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)

# The fuzz targets of tests/fuzz, in a build folder of their own (make fuzz):
# everything they link is instrumented for libFuzzer's coverage and checked
# by AddressSanitizer and UndefinedBehaviorSanitizer, any finding fatal.
option(TESSERA_FUZZ "Build the libFuzzer targets (clang; make fuzz, make fuzz-smoke)" OFF)
if(TESSERA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TESSERA_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++-15)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every dependency is a Debian 12 package (see docker/debian-packages.txt).
find_package(PkgConfig REQUIRED)
find_package(embree 3.13 REQUIRED)
find_package(glm REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)
# OpenImageIO's own CMake config names /usr/include/opencv4 on Debian and fails
# without libopencv-dev; its pkg-config file works everywhere.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(OPENEXR REQUIRED IMPORTED_TARGET OpenEXR)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
find_package(JPEG REQUIRED)  # libjpeg-turbo: tessera-validate's JPEG decoder

# Debian's python3 first: the tests use its python3-openimageio, -numpy and -pytest.
set(Python3_ROOT_DIR /usr)
set(Python3_FIND_STRATEGY LOCATION)
find_program(Python3_EXECUTABLE NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_package(Python3 COMPONENTS Interpreter REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # the workers' HTTP client
# The server's HTTP layer: Boost.Beast and Asio, header-only (Debian libboost-dev).
find_package(Boost 1.74 REQUIRED)
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)

# Scenes and probes the demo, tests and benchmarks use: generated, never downloaded.
set(TESSERA_SCENES_DIR ${CMAKE_BINARY_DIR}/scenes)
file(GLOB SCENE_GENERATOR_SOURCES ${CMAKE_SOURCE_DIR}/tests/scenes/*.py)
add_custom_command(
  OUTPUT ${TESSERA_SCENES_DIR}/cornell.glb
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tests/scenes/make_scenes.py ${TESSERA_SCENES_DIR}
  DEPENDS ${SCENE_GENERATOR_SOURCES}
  COMMENT "Generating the bundled scenes and probes")
add_custom_target(scenes ALL DEPENDS ${TESSERA_SCENES_DIR}/cornell.glb)

# The web page, served by tessera-server from BUILD/web.
file(GLOB WEB_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/web/*.html ${CMAKE_SOURCE_DIR}/web/*.js ${CMAKE_SOURCE_DIR}/web/*.css)
add_custom_target(web ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/web
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${WEB_FILES} ${CMAKE_BINARY_DIR}/web
  DEPENDS ${WEB_FILES})

add_subdirectory(proto)
add_subdirectory(worker)
add_subdirectory(server)
add_subdirectory(cli)
add_subdirectory(bench)

if(TESSERA_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
