# trainer_core: the training kernel and loop, compiled with MSK_FAST_FLAGS
# (top-level CMakeLists.txt). Shared by the trainer and the benches.

add_library(trainer_core STATIC kernel.c train.c)
target_include_directories(trainer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trainer_core PUBLIC msk)
# COMPILE_OPTIONS come after CMAKE_C_FLAGS_RELEASE (-O2), so -O3 wins.
set_source_files_properties(kernel.c train.c PROPERTIES COMPILE_OPTIONS "${MSK_FAST_FLAGS}")

add_executable(trainer main.c run.c eval.c)
target_link_libraries(trainer PRIVATE trainer_core msk OpenMP::OpenMP_C)
if(MSK_MPI)
  target_link_libraries(trainer PRIVATE MPI::MPI_C)
  target_compile_definitions(trainer PRIVATE MSK_HAVE_MPI)
endif()
