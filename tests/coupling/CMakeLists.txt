# Tests of the coupling protocol, the channel and the orchestrator.
# Stand-in solver executables (the synthetic bodies behind run_solver_main) let the integration tests
# run real processes over real shared memory without the physics solvers.
add_executable(coupling_peer_fluid peer_fluid.cpp)
target_link_libraries(coupling_peer_fluid PRIVATE lbfea::coupling)
add_executable(coupling_peer_solid peer_solid.cpp)
target_link_libraries(coupling_peer_solid PRIVATE lbfea::coupling)

lbfea_add_test(coupling_unit_tests SOURCES messages_test.cpp channel_test.cpp fuzz_test.cpp
               LIBS lbfea::coupling LABELS unit TIMEOUT 60)
lbfea_add_test(coupling_integration_tests SOURCES orchestrator_test.cpp
               LIBS lbfea::coupling LABELS integration TIMEOUT 120)
target_link_libraries(coupling_integration_tests PRIVATE lbfea::hdf5)
add_dependencies(coupling_integration_tests coupling_peer_fluid coupling_peer_solid lbfea)

# Until coupling_protocol/CMakeLists.txt adds `add_subdirectory(bench)`.
if(NOT TARGET lbfea-bench-coupling AND EXISTS ${PROJECT_SOURCE_DIR}/coupling_protocol/bench/CMakeLists.txt)
  add_subdirectory(${PROJECT_SOURCE_DIR}/coupling_protocol/bench ${PROJECT_BINARY_DIR}/coupling_protocol/bench)
endif()
