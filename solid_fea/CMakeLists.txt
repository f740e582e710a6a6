# lbfea::solid — the linear finite-element particle solver (paper sections 2.2 and 2.4):
# meshes, shell and tetrahedral elements, CHOLMOD-factorised Newmark integration in a body-fixed
# frame per particle, standalone loads and verification studies; executable lbfea-solid and the
# benchmarks bench-fea (driven by scripts/bench-fea) and bench-packing (docs/packing.md).
file(GLOB_RECURSE LBFEA_SOLID_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/mesh/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/element/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/assembly/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/modal/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/integrate/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/particle/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/coupled/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/packing/*.cpp)
add_library(lbfea_solid STATIC ${LBFEA_SOLID_SOURCES})
add_library(lbfea::solid ALIAS lbfea_solid)
# The packing decides by floating-point comparisons: no fused multiply-adds, so the same seed
# packs the same on machines with and without FMA (packing/packing.hpp).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/packing/packing.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/packing/convex_gap.cpp
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_link_libraries(lbfea_solid
  PUBLIC lbfea::coupling Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE lbfea::cholmod)

add_executable(lbfea-solid main.cpp)
target_link_libraries(lbfea-solid PRIVATE lbfea::solid)

add_executable(bench-packing bench/bench_packing.cpp)
target_link_libraries(bench-packing PRIVATE lbfea::solid)

add_executable(bench-fea bench/bench_fea.cpp)
target_link_libraries(bench-fea PRIVATE lbfea::solid)
