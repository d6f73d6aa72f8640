# Benchmarks (Google Benchmark); figures and commands live in docs/benchmarks.md.
file(GLOB bench_sources CONFIGURE_DEPENDS *_bench.cpp)
foreach(source ${bench_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE eigenpack_renderer benchmark::benchmark)
  if(TARGET eigenpack_core_io)
    target_link_libraries(${name} PRIVATE eigenpack_core_io)
  endif()
  target_compile_definitions(${name} PRIVATE EIGENPACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  eigenpack_warnings(${name})
endforeach()

# A measurement tool, not a benchmark: what per-region cell sizes would buy (docs/compression.md).
if(TARGET eigenpack_core_io)
  add_executable(cell_size_probe CellSizeProbe.cpp)
  target_link_libraries(cell_size_probe PRIVATE eigenpack_core_io eigenpack_renderer)
  eigenpack_warnings(cell_size_probe)
endif()
