# Tiles, passes, the Film that stitches them and the image writers: all the
# server needs of the renderer, without Embree or OpenImageIO.
add_library(tessera_film STATIC
  render/tiling.cpp
  render/film.cpp
  render/adaptive_sampling.cpp
  render/samples_map.cpp
  render/image_write.cpp
)
target_include_directories(tessera_film PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tessera_film PUBLIC PkgConfig::OPENEXR PkgConfig::PNG)

# A scene from its files, without tracing it: the glTF loader, materials,
# textures, the probe and the light table, committed without the Embree BVH
# (Scene::Tracing::None). It links no Embree and no image reader: image_io.cpp
# calls imageReaderModule(), which each binary gets from exactly one of
# tessera_image_reader_oiio (the worker: the OpenImageIO module, dlopen) and
# tessera_image_reader_builtin (tessera-validate: decode/), linked after it.
# Embree's headers are used (scene.h names its handles), its library is not.
add_library(tessera_scene STATIC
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
  render/camera.cpp
  render/gltf_loader.cpp
  render/gltf_accessor.cpp
  render/tangent_frames.cpp
  render/gltf_material.cpp
)
target_include_directories(tessera_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
get_target_property(tessera_embree_includes embree INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(tessera_scene SYSTEM PUBLIC ${tessera_embree_includes})
# The reader is picked by the binary being linked (its TESSERA_BUILTIN_IMAGE_READER
# property), so that it comes after tessera_scene on its link line.
target_link_libraries(tessera_scene PUBLIC tessera_film glm::glm TinyGLTF::TinyGLTF TBB::tbb Threads::Threads
  $<IF:$<BOOL:$<TARGET_PROPERTY:TESSERA_BUILTIN_IMAGE_READER>>,tessera_image_reader_builtin,tessera_image_reader_oiio>)

# The worker's image reader: the OpenImageIO module, loaded on the first image.
add_library(tessera_image_reader_oiio STATIC render/image_reader_loader.cpp)
target_include_directories(tessera_image_reader_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/render)
target_link_libraries(tessera_image_reader_oiio PUBLIC ${CMAKE_DL_LIBS})

# tessera-validate's image reader: PNG, JPEG, Radiance, PFM and OpenEXR
# decoded as OpenImageIO 2.4 decodes them (decode/image_decoders.h), with
# Debian's small libpng, libjpeg-turbo and OpenEXR. tessera_image_decoders is
# the decoders alone (the parity test compares them with the module);
# tessera_image_reader_builtin makes them the binary's imageReaderModule().
add_library(tessera_image_decoders STATIC
  render/builtin_image_reader.cpp
  render/decode/failures.cpp
  render/decode/png.cpp
  render/decode/jpeg.cpp
  render/decode/radiance.cpp
  render/decode/pfm.cpp
  render/decode/openexr.cpp
)
target_include_directories(tessera_image_decoders PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/render)
target_link_libraries(tessera_image_decoders PUBLIC PkgConfig::PNG PkgConfig::OPENEXR JPEG::JPEG glm::glm)
add_library(tessera_image_reader_builtin STATIC render/builtin_image_reader_module.cpp)
target_link_libraries(tessera_image_reader_builtin PUBLIC tessera_image_decoders)

# The render core: a library that knows nothing of the network. The worker
# binary, the tests and the benchmarks link it.
add_library(tessera_render STATIC
  render/sampler.cpp
  render/scrambled_sobol.cpp
  render/technique_allocation.cpp
  render/scene_trace.cpp
  render/integrator.cpp
  render/phong_vertex.cpp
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
target_link_libraries(tessera_render PUBLIC tessera_scene embree)

# The lane kernels' eight-lane (AVX2) build: one object compiled with -mavx2
# (never -mfma, whose fused operations would change bits), without
# link-time optimisation so that no AVX2 code is inlined into baseline
# code; render/phong_vertex.cpp calls it only where the CPU has AVX2.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  add_library(tessera_render_avx2 OBJECT render/phong_vertex_avx2.cpp)
  # -mno-avx512f: with AVX-512 in the global flags (-march=native on such a
  # host) the object would otherwise name its namespace avx512 and share
  # inline bodies with the rest of the build.
  target_compile_options(tessera_render_avx2 PRIVATE -mavx2 -mno-avx512f)
  target_include_directories(tessera_render_avx2 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_property(TARGET tessera_render_avx2 PROPERTY INTERPROCEDURAL_OPTIMIZATION FALSE)
  target_sources(tessera_render PRIVATE $<TARGET_OBJECTS:tessera_render_avx2>)
  target_compile_definitions(tessera_render PRIVATE TESSERA_AVX2_KERNELS=1)
endif()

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

# What `validate scene|probe` prints, for both binaries that run it.
add_library(tessera_asset_statistics STATIC validate/asset_statistics.cpp)
target_include_directories(tessera_asset_statistics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tessera_asset_statistics PUBLIC tessera_scene tessera_cli_arguments nlohmann_json::nlohmann_json)

add_executable(tessera-worker
  cli/main.cpp
  cli/render_command.cpp
  cli/validate_command.cpp
)
target_link_libraries(tessera-worker PRIVATE tessera_asset_statistics tessera_worker_service tessera_cli_arguments nlohmann_json::nlohmann_json)

# The server's upload validator: tessera_scene with the builtin image reader,
# no Embree, no OpenImageIO (validate/main.cpp).
add_executable(tessera-validate validate/main.cpp)
target_link_libraries(tessera-validate PRIVATE tessera_asset_statistics)
set_target_properties(tessera-validate PROPERTIES TESSERA_BUILTIN_IMAGE_READER ON)
