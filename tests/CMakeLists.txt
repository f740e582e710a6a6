# The test suite: GoogleTest executables registered with CTest, labelled
#   unit         fast tests of pieces; also run under ASan+UBSan by scripts/test
#   validation   physics against analytic or published values
#   integration  the real executables, started as a user would
find_package(GTest REQUIRED)
include(GoogleTest)

# Everything the unit-labelled tests need, so the sanitizer build can build just that.
add_custom_target(lbfea-unit-tests)

# lbfea_add_test(<name> SOURCES <files...> LIBS <targets...> LABELS <labels...> [TIMEOUT <s>])
# Each TEST() becomes its own CTest test, carrying the labels.
function(lbfea_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    LBFEA_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LBFEA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       DISCOVERY_TIMEOUT 60)
  if("unit" IN_LIST T_LABELS)
    add_dependencies(lbfea-unit-tests ${name})
  endif()
endfunction()

# A component's tests are built when the component is (see LBFEA_COMPONENTS).
add_subdirectory(foundation)
add_subdirectory(coupling)
if(TARGET lbfea::fluid)
  add_subdirectory(fluid)
endif()
if(TARGET lbfea::solid)
  add_subdirectory(solid)
endif()
# What ParaView's readers load from each kind of output (needs both solvers, and pvpython to run).
if(TARGET lbfea-fluid AND TARGET lbfea-solid)
  add_subdirectory(paraview)
endif()
