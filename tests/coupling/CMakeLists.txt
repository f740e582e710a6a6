# Tests of the coupling protocol, the channel and the orchestrator.
# Stand-in solver executables (the synthetic bodies behind run_solver_main) let the integration tests
# run real processes over real shared memory without the physics solvers.
add_executable(coupling_peer_fluid peer_fluid.cpp)
target_link_libraries(coupling_peer_fluid PRIVATE lbfea::coupling)
add_executable(coupling_peer_solid peer_solid.cpp)
target_link_libraries(coupling_peer_solid PRIVATE lbfea::coupling)

lbfea_add_test(coupling_unit_tests SOURCES messages_test.cpp channel_test.cpp fuzz_test.cpp spreading_test.cpp
               interface_iteration_test.cpp checkpoint_test.cpp
               LIBS lbfea::coupling LABELS unit TIMEOUT 60)
lbfea_add_test(coupling_integration_tests SOURCES orchestrator_test.cpp
               LIBS lbfea::coupling LABELS integration TIMEOUT 120)
target_link_libraries(coupling_integration_tests PRIVATE lbfea::hdf5)
add_dependencies(coupling_integration_tests coupling_peer_fluid coupling_peer_solid lbfea)
if(TARGET lbfea-fluid AND TARGET lbfea-solid)
  target_compile_definitions(coupling_integration_tests PRIVATE LBFEA_REAL_SOLVERS)
  add_dependencies(coupling_integration_tests lbfea-fluid lbfea-solid)
endif()

# A libFuzzer target of the message decoder, built only where clang has libFuzzer (the project's
# compiler may be GCC, so clang compiles it directly), run by CTest for a bounded time (10 s, fixed
# seed). Without clang the seeded mutator of fuzz_test.cpp stays the decoder's fuzz test.
find_program(LBFEA_CLANGXX NAMES clang++ clang++-16 clang++-15 clang++-14)
if(LBFEA_CLANGXX AND NOT DEFINED LBFEA_CLANG_HAS_LIBFUZZER)
  set(probe ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer_probe.cpp)
  file(WRITE ${probe} "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
  execute_process(COMMAND ${LBFEA_CLANGXX} -fsanitize=fuzzer ${probe} -o ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer_probe
                  RESULT_VARIABLE probe_rc OUTPUT_QUIET ERROR_QUIET)
  if(probe_rc EQUAL 0)
    set(LBFEA_CLANG_HAS_LIBFUZZER ON CACHE INTERNAL "clang++ links -fsanitize=fuzzer")
  else()
    set(LBFEA_CLANG_HAS_LIBFUZZER OFF CACHE INTERNAL "clang++ links -fsanitize=fuzzer")
  endif()
endif()
if(LBFEA_CLANG_HAS_LIBFUZZER)
  set(fuzzer ${PROJECT_BINARY_DIR}/bin/coupling_fuzz_decoder)
  set(proto ${PROJECT_SOURCE_DIR}/coupling_protocol/wire)
  add_custom_command(OUTPUT ${fuzzer}
    COMMAND ${LBFEA_CLANGXX} -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
            -I${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_decoder.cpp ${proto}/messages.cpp -o ${fuzzer}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_decoder.cpp ${proto}/messages.cpp ${proto}/messages.hpp
    COMMENT "libFuzzer target of the coupling message decoder (clang)" VERBATIM)
  add_custom_target(coupling_fuzz_decoder ALL DEPENDS ${fuzzer})
  add_dependencies(lbfea-unit-tests coupling_fuzz_decoder)
  add_test(NAME coupling_fuzz_decoder
           COMMAND ${fuzzer} -max_total_time=10 -seed=1 -rss_limit_mb=2048 -print_final_stats=1)
  set_tests_properties(coupling_fuzz_decoder PROPERTIES LABELS unit TIMEOUT 60)
endif()

# Scripted checks through the real solvers (Debian's /usr/bin/python3 with numpy and h5py).
function(lbfea_add_script_test name timeout)
  add_test(NAME ${name} COMMAND /usr/bin/python3 ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS integration TIMEOUT ${timeout} ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endfunction()
if(TARGET lbfea-fluid AND TARGET lbfea-solid)
  # The paper's single-particle checks and standalone replay (paper_cases.py).
  lbfea_add_script_test(coupling.paper_cases 600
                        ${CMAKE_CURRENT_SOURCE_DIR}/paper_cases.py ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  # Issue 15's small suspension: 8 red cells at 30 % across Lees-Edwards faces (suspension_check.py).
  lbfea_add_script_test(coupling.suspension_check 600
                        ${CMAKE_CURRENT_SOURCE_DIR}/suspension_check.py ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  # The 1D coupling experiment of paper 2.7: measured stability against the linearised step map's
  # spectral radius (scripts/stability-map, coarse maps).
  lbfea_add_script_test(coupling.stability_map 600
                        ${PROJECT_SOURCE_DIR}/scripts/stability-map --quick --maps k,substeps
                        --lbfea ${PROJECT_BINARY_DIR}/bin/lbfea --out ${CMAKE_CURRENT_BINARY_DIR}/stability-map)
  # Hard coupled scenes: run within their bound or stop cleanly (hard_cases.py).
  lbfea_add_script_test(coupling.hard_cases 900
                        ${CMAKE_CURRENT_SOURCE_DIR}/hard_cases.py ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  # Checkpoint and restart (restart_cases.py): kill -9 of either solver or the orchestrator, then
  # --restart, ends bit-identical; damaged or foreign checkpoints are refused (exit 2); a full disk
  # (a 12 MiB tmpfs; skipped, exit 77, where it cannot be mounted) keeps the previous checkpoint.
  foreach(mode kill refuse disk-full)
    lbfea_add_script_test(coupling.restart_${mode} 300
                          ${CMAKE_CURRENT_SOURCE_DIR}/restart_cases.py ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
                          ${mode})
  endforeach()
  set_tests_properties(coupling.restart_disk-full PROPERTIES SKIP_RETURN_CODE 77)
endif()
