# lbfea::fluid — the D3Q19 lattice-Boltzmann solver (paper section 2.1) and bin/lbfea-fluid.
file(GLOB_RECURSE LBFEA_FLUID_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER LBFEA_FLUID_SOURCES EXCLUDE REGEX "/(main|bench/.*)\\.cpp$")
add_library(lbfea_fluid STATIC ${LBFEA_FLUID_SOURCES})
add_library(lbfea::fluid ALIAS lbfea_fluid)
target_link_libraries(lbfea_fluid PUBLIC lbfea::coupling OpenMP::OpenMP_CXX)

add_executable(lbfea-fluid main.cpp)
target_link_libraries(lbfea-fluid PRIVATE lbfea::fluid)

# The bandwidth and MLUPS benchmark behind scripts/bench-lbm.
add_executable(bench-lbm-bin bench/bench_lbm.cpp)
target_link_libraries(bench-lbm-bin PRIVATE lbfea::fluid nlohmann_json::nlohmann_json)

# The cost of moving particles (link finding, refill, bounce-back) beside the fluid step.
add_executable(bench-particles-bin bench/bench_particles.cpp)
target_link_libraries(bench-particles-bin PRIVATE lbfea::fluid nlohmann_json::nlohmann_json)
# The near-contact model's cost beside the fluid step, behind scripts/bench-contact.
add_executable(bench-contact-bin bench/bench_contact.cpp)
target_link_libraries(bench-contact-bin PRIVATE lbfea::fluid nlohmann_json::nlohmann_json)

# The enclosure test's fill rule relies on edge functions being exactly antisymmetric and exactly
# zero at a triangle's vertices: no fused multiply-add contraction there. The link tracker must give
# the link finder's crossings bit for bit (both evaluate link/detail/crossing.hpp): compiled alike.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/link/link_finder.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/link/link_tracker.cpp
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
