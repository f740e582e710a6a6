lbfea_add_test(foundation_case_file_test SOURCES case_file_test.cpp LIBS lbfea::coupling LABELS unit)
lbfea_add_test(foundation_units_test SOURCES units_test.cpp LIBS lbfea::coupling LABELS unit)
lbfea_add_test(foundation_io_test SOURCES io_test.cpp LIBS lbfea::coupling lbfea::hdf5 LABELS unit)
add_test(NAME foundation.layout_boundaries
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layout_boundaries.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(foundation.layout_boundaries PROPERTIES LABELS unit)
# The command-line contract, through the real executables (needs lbfea-fluid and cases/poiseuille.toml).
if(TARGET lbfea-fluid)
  lbfea_add_test(foundation_cli_test SOURCES cli_test.cpp LIBS nlohmann_json::nlohmann_json LABELS integration)
  add_dependencies(foundation_cli_test lbfea lbfea-fluid)
  if(TARGET lbfea-solid)  # the coupled checks (status line, the solid's dt)
    add_dependencies(foundation_cli_test lbfea-solid)
  endif()
endif()
# Every shipped case runs to status ok (needs both solvers).
if(TARGET lbfea-fluid AND TARGET lbfea-solid)
  add_test(NAME foundation.all_cases_run
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/all_cases.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(foundation.all_cases_run PROPERTIES LABELS integration TIMEOUT 900)
endif()
