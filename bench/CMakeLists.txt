# Benchmarks (make bench -> bench/run.sh). tessera-bench-render measures the
# path tracer's speed on the bundled scenes against a raw Embree loop on the
# same geometry; bench/mitsuba/ compares time and error with Mitsuba 3.
add_executable(tessera-bench-render
  render_bench.cpp
  raw_embree.cpp
  ray_pool.cpp
)
target_link_libraries(tessera-bench-render PRIVATE tessera_render embree TBB::tbb)
add_dependencies(tessera-bench-render scenes)

# tessera-bench-probe: the load time and memory of a light probe of a
# downloadable size (a 4096x2048 .hdr it writes itself).
add_executable(tessera-bench-probe probe_bench.cpp)
target_link_libraries(tessera-bench-probe PRIVATE tessera_render TBB::tbb)
