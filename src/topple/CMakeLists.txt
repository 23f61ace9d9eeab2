# One static library per module; each links only the modules below it (docs/ARCHITECTURE.md):
#   core <- config, dem, cfd;  dem, cfd <- coupling;  dem <- io;  io, config, coupling <- scenario <- app
function(topple_module name)
  cmake_parse_arguments(M "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(srcs)
    add_library(topple_${name} STATIC ${srcs})
  else()
    add_library(topple_${name} INTERFACE)
  endif()
  get_target_property(kind topple_${name} TYPE)
  if(kind STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(topple_${name} INTERFACE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(topple_${name} INTERFACE ${M_DEPS})
  else()
    target_include_directories(topple_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(topple_${name} PUBLIC ${M_DEPS})
  endif()
endfunction()

topple_module(core DEPS fmt::fmt OpenMP::OpenMP_CXX)
topple_module(config DEPS topple_core toml11::toml11)
topple_module(dem DEPS topple_core)
topple_module(cfd DEPS topple_core)
topple_module(coupling DEPS topple_dem topple_cfd)
topple_module(io DEPS topple_dem ${XXHASH_LIBRARY})
target_include_directories(topple_io PUBLIC ${XXHASH_INCLUDE_DIR})
topple_module(scenario DEPS topple_io topple_config topple_dem topple_coupling nlohmann_json::nlohmann_json)

add_executable(topple app/main.cpp)
target_link_libraries(topple PRIVATE topple_scenario CLI11::CLI11)
# The run writes its plots with tools/plot/plot_run.py from the source tree (and `topple report` its pages
# with tools/report/report.py).
target_compile_definitions(topple_scenario PRIVATE TOPPLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
