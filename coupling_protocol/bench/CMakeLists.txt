# lbfea-bench-coupling: round-trip latency of the channel and the coupling's share of a step
# (run through scripts/bench-coupling).
add_executable(lbfea-bench-coupling bench_coupling.cpp)
target_link_libraries(lbfea-bench-coupling PRIVATE lbfea::coupling OpenMP::OpenMP_CXX)
