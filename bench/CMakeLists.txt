# Benchmarks: programs that print measured numbers beside their baselines
# (geometry evaluation speed, network evaluation speed). None yet.
