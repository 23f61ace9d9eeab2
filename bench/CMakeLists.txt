# Google Benchmark micro-benchmarks of the hot loops (whole-case benchmarks are scripts: bench/*.sh).
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/micro/bench_*.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE topple_scenario benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE TOPPLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
