# Benchmarks: programs that print measured numbers beside their baselines or
# targets in one run. Not part of ctest (no timed assertions in tests).
# optimizer_core and validator_core bring C++ (OpenCV, Simbody shims).
enable_language(CXX)
add_executable(bench_geometry bench_geometry.c)
target_link_libraries(bench_geometry PRIVATE msk)
# bench_native_geometry: time per muscle of the native geometry with exact
# derivatives (issue 16), values / first / second order.
add_executable(bench_native_geometry bench_native_geometry.c)
target_link_libraries(bench_native_geometry PRIVATE msk)

# bench_trainer: training throughput of train_muscle on one muscle, and the
# evaluation of all muscle networks (bench_trainer.sh runs it beside PyTorch,
# bench_trainer.py). Links the trainer's kernel library (trainer/: fast-math
# flags, -march=MSK_ARCH). bench_arch.sh builds both for native and x86-64-v3.
if(TARGET trainer_core)
  add_executable(bench_trainer bench_trainer.c)
  target_link_libraries(bench_trainer PRIVATE trainer_core msk)
endif()

# bench_capacity: time per `optimizer capacity` solve (Ipopt on the networks
# and on the reference geometry, and the closed form), and for all DOFs and
# poses of one model. Run from the repository root: build/bench/bench_capacity.
add_executable(bench_capacity bench_capacity.c)
target_link_libraries(bench_capacity PRIVATE optimizer_core msk)

# bench_skeleton: time per point of the skeleton's inverse dynamics with
# contact (values; values + Jacobian) beside Simbody's inverse dynamics (the
# validator's shim: linked with the C++ driver).
if(TARGET validator_core)
  enable_language(CXX)
  add_executable(bench_skeleton bench_skeleton.c)
  target_link_libraries(bench_skeleton PRIVATE validator_core msk)
endif()

# bench_muscles: time per point of the predictive simulations' muscles (92
# networks, muscle equations, metabolics, torques), values and Jacobian.
# The baseline line times the scalar value path (core/src/muscle_set_internal.h).
add_executable(bench_muscles bench_muscles.c)
target_link_libraries(bench_muscles PRIVATE optimizer_core msk)
target_include_directories(bench_muscles PRIVATE ${CMAKE_SOURCE_DIR}/core/src)

# bench_predict: time per constraint Jacobian of the predictive problem.
add_executable(bench_predict bench_predict.c)
target_link_libraries(bench_predict PRIVATE optimizer_core msk)
