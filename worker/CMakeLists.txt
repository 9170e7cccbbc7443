# Tiles, passes, the Film that stitches them and the image writers: all the
# server needs of the renderer, without Embree or OpenImageIO.
add_library(tessera_film STATIC
  render/tiling.cpp
  render/film.cpp
  render/image_write.cpp
)
target_include_directories(tessera_film PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tessera_film PUBLIC PkgConfig::OPENEXR PkgConfig::PNG)

# The render core: a library that knows nothing of the network. The worker
# binary, the tests and the benchmarks link it.
add_library(tessera_render STATIC
  render/sampler.cpp
  render/scrambled_sobol.cpp
  render/distribution.cpp
  render/warp.cpp
  render/phong.cpp
  render/pbr_mapping.cpp
  render/dielectric.cpp
  render/texture.cpp
  render/probe_mapping.cpp
  render/environment.cpp
  render/image_io.cpp
  render/scene.cpp
  render/scene_builder.cpp
  render/lights.cpp
  render/light_tree.cpp
  render/spherical_triangle.cpp
  render/technique_allocation.cpp
  render/camera.cpp
  render/gltf_loader.cpp
  render/gltf_accessor.cpp
  render/tangent_frames.cpp
  render/gltf_material.cpp
  render/integrator.cpp
  render/path_wave.cpp
  render/embree_device.cpp
  render/render.cpp
)
target_include_directories(tessera_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Link-time optimisation inlines the sampler, the BRDF and the warps into the
# integrator's loop across files: 4-7% fewer instructions per path, measured
# with callgrind on the bundled scenes. It changes no result: without
# -ffast-math, and with -ffp-contract=off (top-level CMakeLists.txt), inlining
# leaves every float operation as it was.
option(TESSERA_LTO "Link-time optimisation of the render core" ON)
if(TESSERA_LTO)
  include(CheckIPOSupported)
  check_ipo_supported(RESULT tessera_ipo_supported OUTPUT tessera_ipo_output LANGUAGES CXX)
  if(tessera_ipo_supported)
    set_property(TARGET tessera_render PROPERTY INTERPROCEDURAL_OPTIMIZATION TRUE)
  else()
    message(STATUS "TESSERA_LTO: not supported here (${tessera_ipo_output}); building without it")
  endif()
endif()
target_link_libraries(tessera_render PUBLIC tessera_film embree glm::glm TinyGLTF::TinyGLTF
  TBB::tbb Threads::Threads ${CMAKE_DL_LIBS})

# Image reading through OpenImageIO, a module the render core loads on the
# first image it reads (render/image_reader_module.h): BUILD/lib, found from
# BUILD/bin. Every user of the render core gets it built.
add_library(tessera_image_io MODULE render/oiio_image_reader.cpp)
target_include_directories(tessera_image_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/render)
target_link_libraries(tessera_image_io PRIVATE PkgConfig::OIIO)
set_target_properties(tessera_image_io PROPERTIES CXX_VISIBILITY_PRESET hidden PREFIX "lib" OUTPUT_NAME tessera_image_io)
add_dependencies(tessera_render tessera_image_io)

# The worker side of the service: tasks in, tile results out.
add_library(tessera_worker_service STATIC
  service/render_task.cpp
  service/task_runner.cpp
  service/pipe_worker.cpp
  service/asset_cache.cpp
  service/farm_worker.cpp
  service/queue_discovery.cpp
  service/server_get.cpp
)
target_include_directories(tessera_worker_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/service)
target_link_libraries(tessera_worker_service PUBLIC tessera_render tessera_proto PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)

add_library(tessera_cli_arguments STATIC cli/arguments.cpp)
target_include_directories(tessera_cli_arguments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(tessera-worker
  cli/main.cpp
  cli/render_command.cpp
  cli/validate_command.cpp
)
target_link_libraries(tessera-worker PRIVATE tessera_worker_service tessera_cli_arguments nlohmann_json::nlohmann_json)
