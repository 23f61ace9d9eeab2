find_package(GTest REQUIRED)
include(GoogleTest)

# tests/unit/test_*.cpp -> one executable each, label "unit".
# tests/validation/validate_*.cpp -> one executable each, label "validation" (and "long" when the
# file name ends in _long: those stay out of `make test`).
function(topple_gtest file label)
  get_filename_component(name ${file} NAME_WE)
  add_executable(${name} ${file})
  # config and core tests need only config: they build while the engine is being changed.
  if(name MATCHES "^test_(config|core)")
    target_link_libraries(${name} PRIVATE topple_config GTest::gtest GTest::gtest_main)
  elseif(name MATCHES "^(test|validate)_cfd")
    # The fluid solver's tests link the fluid alone (cfd depends on core only).
    target_link_libraries(${name} PRIVATE topple_cfd GTest::gtest GTest::gtest_main)
  elseif(name MATCHES "^(test|validate)_coupling")
    target_link_libraries(${name} PRIVATE topple_coupling GTest::gtest GTest::gtest_main)
  else()
    target_link_libraries(${name} PRIVATE topple_scenario GTest::gtest GTest::gtest_main)
  endif()
  target_compile_definitions(${name} PRIVATE TOPPLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             TOPPLE_BINARY="$<TARGET_FILE:topple>")
  # Some run topple itself (a calibration's specimens are child processes of it).
  add_dependencies(${name} topple)
  # One label per test: a list would have to survive gtest_discover_tests' generated script, where its
  # ';' splits it into a property name (and a _long test would then run in `make test`).
  set(labels ${label})
  set(timeout 1500)
  if(name MATCHES "_long$")
    set(labels long)
    set(timeout 7200)
  endif()
  # One thread each: ctest runs tests side by side on the two cores (thread independence is tested by
  # tests/determinism).
  # COST (seconds, measured): ctest -j starts the longest tests first, so that no long one is left alone at the
  # end with the other core idle. A fresh clone has no timing history; these are what it goes by.
  set(cost 0)
  if(DEFINED topple_test_cost_${name})
    set(cost ${topple_test_cost_${name}})
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS ${labels} TIMEOUT ${timeout} ENVIRONMENT "OMP_NUM_THREADS=1"
                       COST ${cost} DISCOVERY_TIMEOUT 60)
endfunction()

# The longest gtest executables' tests (seconds each, 2026-12-21, `ctest -j2 -LE long` alone on 2 cores).
set(topple_test_cost_validate_joint_calibration 110)
set(topple_test_cost_validate_calibration 80)
set(topple_test_cost_validate_direct_shear 18)

file(GLOB unit_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp)
foreach(t ${unit_tests})
  topple_gtest(${t} unit)
endforeach()
file(GLOB validation_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/validation/validate_*.cpp)
foreach(t ${validation_tests})
  topple_gtest(${t} validation)
endforeach()

# Bad cases: each tests/bad_cases/*.toml must be refused by `topple check` with a non-zero exit code
# and a message that matches its "# expect: REGEX" line, without writing anything.
file(GLOB bad_cases CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bad_cases/*.toml)
foreach(c ${bad_cases})
  get_filename_component(name ${c} NAME_WE)
  add_test(NAME bad_case.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_cases/run_bad_case.sh $<TARGET_FILE:topple> ${c})
  set_tests_properties(bad_case.${name} PROPERTIES LABELS unit)
endforeach()

# Determinism: thread count and checkpoint/resume give bitwise identical output.
file(GLOB determinism_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/determinism/*.sh)
foreach(t ${determinism_tests})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME determinism.${name}
           COMMAND bash ${t} $<TARGET_FILE:topple> ${PROJECT_SOURCE_DIR})
  # 15-70 s each (2026-12-21): after the quick slopes and the calibrations, before the short tests.
  set_tests_properties(determinism.${name} PROPERTIES LABELS determinism TIMEOUT 600 COST 50)
endforeach()

# Command-line behaviour (run directory, diverging runs, help).
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(t ${cli_tests})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${t} $<TARGET_FILE:topple> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.${name} PROPERTIES LABELS unit TIMEOUT 300)
endforeach()
# The quick dry slope runs to collapse (a few minutes on 2 cores): its own label and limit.
# COST: the two quick slopes start first, side by side, one thread each (tests/cli/slope_quick.sh,
# slope_flow_quick.sh). On these two cores that took 131 s where the two at 2 threads one after the other took
# 185 s (their first 30 g, 2026-12-21): the 4,500-ball slopes gain only 1.42 (dry) and 1.17 (flow) from a
# second thread. (A 2-thread run beside another test slows down more than its share: 16 min instead of 6 on
# 2026-12-17; so neither uses two.)
set_tests_properties(cli.slope_quick PROPERTIES LABELS validation TIMEOUT 1800 COST 10000)
# The quick submerged slope under a flow to collapse (issue 14).
set_tests_properties(cli.slope_flow_quick PROPERTIES LABELS validation TIMEOUT 1800 COST 9000)
# The fluidized bed (90 s) after them.
set_tests_properties(cli.fluidized_bed PROPERTIES COST 90)
