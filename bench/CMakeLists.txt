# Benchmarks: programs that print measured numbers beside their baselines or
# targets in one run. Not part of ctest (no timed assertions in tests).
add_executable(bench_geometry bench_geometry.c)
target_link_libraries(bench_geometry PRIVATE msk)
