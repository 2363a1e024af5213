# Tests, registered with ctest. Every test gets MSK_SHARED (the shared,
# read-only data: models and OpenSim reference numbers) in its environment.

set(MSK_REFERENCE_TOLERANCE 1e-10 CACHE STRING
    "Largest |native - OpenSim 4.3| accepted for lengths and moment arms (m)")

# Every tests/test_*.c is one C test; CONFIGURE_DEPENDS picks up new ones.
# MSK_SHARED_DEFAULT is the fallback when MSK_SHARED is not in the environment.
file(GLOB MSK_C_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
foreach(source ${MSK_C_TESTS})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE msk)
  target_compile_definitions(${name} PRIVATE MSK_SHARED_DEFAULT="${MSK_SHARED}")
  add_test(NAME ${name} COMMAND ${name})
endforeach()
# test_dataset and test_weights also make foreign and edited HDF5 files with
# the HDF5 API.
foreach(name test_dataset test_weights)
  if(TARGET hdf5::hdf5)
    target_link_libraries(${name} PRIVATE hdf5::hdf5)
  else()
    target_include_directories(${name} PRIVATE ${HDF5_C_INCLUDE_DIRS})
    target_link_libraries(${name} PRIVATE ${HDF5_C_LIBRARIES})
  endif()
endforeach()

# test_train_known trains through the trainer's library.
target_link_libraries(test_train_known PRIVATE trainer_core)

# Comparison tools used by the script tests.
foreach(tool tsv_compare osim_compare dataset_check weights_example perturb_weights weights_equal)
  add_executable(${tool} ${tool}.c)
  target_link_libraries(${tool} PRIVATE msk)
endforeach()

find_program(BASH bash REQUIRED)

# validator run: perturbed, damaged and foreign networks; same seed, same summary.
add_test(NAME validator_cli
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/validator_cli.sh $<TARGET_FILE:sampler>
                 $<TARGET_FILE:trainer> $<TARGET_FILE:validator> $<TARGET_FILE:perturb_weights>)

# sampler run / export: determinism, kill + resume, round trip through eval,
# bounds and uniformity, h5dump, damaged files.
add_test(NAME sampler_run
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/sampler_run.sh $<TARGET_FILE:sampler>
                 $<TARGET_FILE:tsv_compare> $<TARGET_FILE:dataset_check>)

# The numpy snippet of weights/README.md against msk_mlp_gradient (skipped
# without /usr/bin/python3, h5py and numpy).
add_test(NAME weights_readme
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/weights_readme.sh
                 $<TARGET_FILE:weights_example> ${CMAKE_SOURCE_DIR}/weights/README.md)
set_tests_properties(weights_readme PROPERTIES SKIP_RETURN_CODE 77)

add_test(NAME sampler_cli
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/sampler_cli.sh $<TARGET_FILE:sampler>)
# trainer run / eval on a tiny dataset: same networks with 1 and 2 threads,
# eval against the samples, --resume / --force, damaged weights.
add_test(NAME trainer_cli
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/trainer_cli.sh $<TARGET_FILE:trainer>
                 $<TARGET_FILE:sampler> $<TARGET_FILE:tsv_compare> $<TARGET_FILE:weights_equal>)

# Broken variants of the shared model and bad TSV inputs: exit 1, one line
# naming file and line, never a crash.
add_test(NAME bad_osim
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/bad_osim.sh $<TARGET_FILE:sampler>)

# One test per muscle of the OpenSim 4.3 reference data.
set(MSK_REFERENCE_DIR "${MSK_SHARED}/reference/opensim43")
file(GLOB MSK_REFERENCE_INPUTS "${MSK_REFERENCE_DIR}/*.inputs.tsv")
list(LENGTH MSK_REFERENCE_INPUTS n_reference)
if(n_reference EQUAL 0)
  message(WARNING "no reference data in ${MSK_REFERENCE_DIR}: set MSK_SHARED")
endif()
# Fails loudly when the shared data are missing, instead of running no
# reference test at all.
add_test(NAME reference_data_present
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/reference_data_present.sh)
foreach(input ${MSK_REFERENCE_INPUTS})
  get_filename_component(file ${input} NAME)
  string(REPLACE ".inputs.tsv" "" muscle ${file})
  add_test(NAME eval_reference_${muscle}
           COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/eval_reference.sh
                   $<TARGET_FILE:sampler> $<TARGET_FILE:tsv_compare>
                   ${muscle} ${MSK_REFERENCE_TOLERANCE})
endforeach()

# `sampler scale` against OpenSim's ScaleTool output: every number of the
# written .osim (osim_compare, 1e-10 relative, spec 3b), and the geometry.
foreach(case 12 14)
  add_test(NAME scale_reference_case${case}
           COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/scale_reference.sh
                   $<TARGET_FILE:sampler> $<TARGET_FILE:tsv_compare>
                   $<TARGET_FILE:osim_compare> ${case} ${MSK_REFERENCE_TOLERANCE})
endforeach()

get_property(msk_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${msk_tests} PROPERTIES ENVIRONMENT "MSK_SHARED=${MSK_SHARED}")

if(MSK_FUZZ)
  # libFuzzer targets: run e.g. `build/tests/fuzz_tsv -max_total_time=60`.
  foreach(target fuzz_tsv fuzz_osim)
    add_executable(${target} fuzz/${target}.c)
    target_link_libraries(${target} PRIVATE msk)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()

# test_plot draws through libmskplot (plots/); its OpenCV shim is C++, so the
# test links with the C++ driver (CXX must be enabled in this directory).
enable_language(CXX)
target_link_libraries(test_plot PRIVATE mskplot)

# test_simbody compares the validator's Simbody system (validator_core, a C++
# shim: linked with the C++ driver, CXX is enabled above) with the core.
target_link_libraries(test_simbody PRIVATE validator_core)

# test_dynamics integrates muscle-tendon dynamics through the validator's
# dynamic audit (validator_audit: CVODES, and C++ through its plots); networks,
# when a training has written them, come from weights/Hamner_modified.
target_link_libraries(test_dynamics PRIVATE validator_audit)
# test_audit_stats checks the static audit's statistics (validator_audit).
target_link_libraries(test_audit_stats PRIVATE validator_audit)
target_compile_definitions(test_dynamics PRIVATE
                           MSK_WEIGHTS_DEFAULT="${CMAKE_SOURCE_DIR}/weights/Hamner_modified")

# test_skeleton integrates the Simbody skeleton with the muscles through the
# skeleton audit (validator_audit, which links validator_core); networks from
# weights/Hamner_modified.
target_link_libraries(test_skeleton PRIVATE validator_audit)
target_compile_definitions(test_skeleton PRIVATE
                           MSK_WEIGHTS_DEFAULT="${CMAKE_SOURCE_DIR}/weights/Hamner_modified")

# morphosim run --quick end to end: stamps, a second run does nothing, a run
# killed in the trainer resumes.
add_test(NAME pipeline_quick
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/pipeline_quick.sh $<TARGET_FILE:morphosim>
                 $<TARGET_FILE:weights_equal>)
set_tests_properties(pipeline_quick PROPERTIES ENVIRONMENT "MSK_SHARED=${MSK_SHARED}" TIMEOUT 600)

# SIGKILL at several moments of sampler and trainer runs, then --resume: the
# same bytes and networks as an uninterrupted run.
add_test(NAME kill_resume
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/kill_resume.sh $<TARGET_FILE:sampler> $<TARGET_FILE:trainer>
                 $<TARGET_FILE:weights_equal>)
set_tests_properties(kill_resume PROPERTIES ENVIRONMENT "MSK_SHARED=${MSK_SHARED}" TIMEOUT 600)

# Two committed networks retrained from the default recipe, bit for bit. The
# committed networks were trained by an AVX-512 build of the training kernel
# (its float sums go 16 lanes at a time; an AVX2 build sums 8 at a time and
# ends ~1e-7 away), without sanitizers (their instrumentation changes how the
# kernel is vectorised): the test reports ctest's skip for other builds.
include(CheckCSourceCompiles)
list(JOIN MSK_FAST_FLAGS " " CMAKE_REQUIRED_FLAGS)
check_c_source_compiles("#ifndef __AVX512F__\n#error no AVX-512\n#endif\nint main(void) { return 0; }"
                        MSK_TRAINER_AVX512)
unset(CMAKE_REQUIRED_FLAGS)
add_test(NAME retrain_committed
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/retrain_committed.sh $<TARGET_FILE:sampler> $<TARGET_FILE:trainer>
                 $<TARGET_FILE:weights_equal> ${CMAKE_SOURCE_DIR}/weights/Hamner_modified
                 $<IF:$<AND:$<BOOL:${MSK_TRAINER_AVX512}>,$<NOT:$<BOOL:${MSK_SANITIZE}>>,$<NOT:$<BOOL:${MSK_FUZZ}>>>,avx512,other>)
set_tests_properties(retrain_committed PROPERTIES ENVIRONMENT "MSK_SHARED=${MSK_SHARED}" TIMEOUT 600
                     SKIP_RETURN_CODE 77)

# mpirun -n 2 sampler run / trainer run equal one process (skipped without mpirun).
add_test(NAME mpi_equal
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/mpi_equal.sh $<TARGET_FILE:sampler> $<TARGET_FILE:trainer>
                 $<TARGET_FILE:weights_equal>)
set_tests_properties(mpi_equal PROPERTIES ENVIRONMENT "MSK_SHARED=${MSK_SHARED}" SKIP_RETURN_CODE 77)

# test_optimizer: the optimizer's NLP layer (Ipopt) and capacity problem on
# the committed networks; optimizer_cli: `optimizer capacity` end to end and
# its refusals of altered or unvetted weights (copies in a temporary dir).
target_link_libraries(test_optimizer PRIVATE optimizer_core)
# test_predict_stall: phase 1's stopping rules (optimizer/predict_stall.c).
target_link_libraries(test_predict_stall PRIVATE optimizer_core)
# test_mumps_order: MUMPS's ordering as the best of several Scotch seeds.
# Nothing in it calls Ipopt, and its own dmumps_c (mumps_order.c) leaves
# none of MUMPS's symbols for the linker to need: MUMPS is kept explicitly.
target_link_libraries(test_mumps_order PRIVATE optimizer_core "-Wl,--push-state,--no-as-needed"
                      ${DMUMPS_SEQ_LIBRARY} "-Wl,--pop-state")
target_compile_definitions(test_optimizer PRIVATE
                           MSK_WEIGHTS_DEFAULT="${CMAKE_SOURCE_DIR}/weights/Hamner_modified")
add_test(NAME optimizer_cli
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/optimizer_cli.sh $<TARGET_FILE:optimizer>
                 $<TARGET_FILE:perturb_weights> ${CMAKE_SOURCE_DIR}/weights/Hamner_modified)
set_tests_properties(optimizer_cli test_optimizer PROPERTIES ENVIRONMENT "MSK_SHARED=${MSK_SHARED}")
# test_capacity_paper: `optimizer capacity --protocol paper` (issue 16)
# against an optimum from spec 3.3's text, its NLP's derivatives, and the
# scaled muscle parameters from core (issue 14) against msk_muscle_set.
target_link_libraries(test_capacity_paper PRIVATE optimizer_core)
target_compile_definitions(test_capacity_paper PRIVATE
                           MSK_WEIGHTS_DEFAULT="${CMAKE_SOURCE_DIR}/weights/Hamner_modified")
set_tests_properties(test_capacity_paper PROPERTIES ENVIRONMENT "MSK_SHARED=${MSK_SHARED}")

# Sanitizer builds: suppress leaks inside libhdf5 (tests/lsan.supp), and do
# not check leaks under mpirun, where OpenMPI's dlopen'ed components leak
# from MPI_Init (their frames have no module to suppress by).
if(MSK_SANITIZE)
  get_property(msk_all_tests DIRECTORY PROPERTY TESTS)
  set_property(TEST ${msk_all_tests} APPEND PROPERTY ENVIRONMENT
               "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
  if(TEST mpi_equal)
    set_property(TEST mpi_equal APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  endif()
endif()

# optimizer dynamics: OpenSim 4.5.2's inverse dynamics with smooth contact
# (reference/opensim452-dynamics) to 1e-8, the Jacobian file, bad input.
add_test(NAME dynamics_cli
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/dynamics_cli.sh $<TARGET_FILE:optimizer>
                 $<TARGET_FILE:tsv_compare>)
set_tests_properties(dynamics_cli PROPERTIES ENVIRONMENT "MSK_SHARED=${MSK_SHARED}")

# test_skeleton_simbody: the core skeleton against the validator's Simbody
# system (validator_core: C++, linked with the C++ driver).
target_link_libraries(test_skeleton_simbody PRIVATE validator_core)

# test_muscle_set: the predictive simulations' muscles with the committed
# vetted networks (loaded through optimizer_core's cap_networks_load).
target_link_libraries(test_muscle_set PRIVATE optimizer_core)
target_include_directories(test_muscle_set PRIVATE ${CMAKE_SOURCE_DIR}/core/src)
target_compile_definitions(test_muscle_set PRIVATE
                           MSK_WEIGHTS_DEFAULT="${CMAKE_SOURCE_DIR}/weights/Hamner_modified")
# test_muscle_set_native: the same set on the native geometry (issue 16);
# muscle_set_internal.h's scalar path is private to core.
target_include_directories(test_muscle_set_native PRIVATE ${CMAKE_SOURCE_DIR}/core/src)

# test_contact_audit: the validator's contact audit (validator_audit): the
# forward map and block Jacobian of the sprint model with ground contact, and
# the network-vs-reference divergence on the committed networks, bounded so
# that a perturbed network fails it.
target_link_libraries(test_contact_audit PRIVATE validator_audit)
target_compile_definitions(test_contact_audit PRIVATE
                           MSK_WEIGHTS_DEFAULT="${CMAKE_SOURCE_DIR}/weights/Hamner_modified")
set_tests_properties(test_contact_audit PROPERTIES TIMEOUT 300)

# optimizer muscles: against an independent numpy evaluation, the Jacobian
# file, bad input.
add_test(NAME muscles_cli
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/muscles_cli.sh $<TARGET_FILE:optimizer>
                 $<TARGET_FILE:trainer> ${CMAKE_SOURCE_DIR}/weights/Hamner_modified)
set_tests_properties(muscles_cli PROPERTIES ENVIRONMENT "MSK_SHARED=${MSK_SHARED}")

# test_predict: the predictive simulation's NLP derivatives on a small mesh.
target_link_libraries(test_predict PRIVATE optimizer_core)
target_compile_definitions(test_predict PRIVATE
                           MSK_WEIGHTS_DEFAULT="${CMAKE_SOURCE_DIR}/weights/Hamner_modified")

# optimizer predict end to end on a small mesh (a few iterations).
add_test(NAME predict_cli
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/predict_cli.sh $<TARGET_FILE:optimizer>
                 ${CMAKE_SOURCE_DIR}/weights/Hamner_modified)
set_tests_properties(predict_cli PROPERTIES ENVIRONMENT "MSK_SHARED=${MSK_SHARED}")

# test_predict_forward: the forward-simulation check of a predictive solution
# (CVODES from node 0 under the solution's controls) on a small sprint mesh.
target_link_libraries(test_predict_forward PRIVATE optimizer_core)
target_compile_definitions(test_predict_forward PRIVATE
                           MSK_WEIGHTS_DEFAULT="${CMAKE_SOURCE_DIR}/weights/Hamner_modified")
set_tests_properties(test_predict_forward PROPERTIES TIMEOUT 300)

# test_predict_solution: a free-shape marathon solved on a 2-interval mesh;
# the ties, bounds, height and BMI hold at the solution, its forward check
# uses its own body, a resume stays at it; a free-volume marathon on 4
# intervals: ties, bounds, twins and total volume (issue 16).
target_link_libraries(test_predict_solution PRIVATE optimizer_core)
target_compile_definitions(test_predict_solution PRIVATE
                           MSK_WEIGHTS_DEFAULT="${CMAKE_SOURCE_DIR}/weights/Hamner_modified")
set_tests_properties(test_predict_solution PROPERTIES TIMEOUT 1200)

# optimizer table1 end to end on a tiny mesh.
add_test(NAME table1_cli
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/table1_cli.sh $<TARGET_FILE:optimizer>
                 ${CMAKE_SOURCE_DIR}/weights/Hamner_modified)
set_tests_properties(table1_cli PROPERTIES ENVIRONMENT "MSK_SHARED=${MSK_SHARED}")

# test_vector_math: core/src/vector_math.h (private) with the flags
# muscle_point_vector.c is compiled with (MSK_VECTOR_MATH_FLAGS).
target_include_directories(test_vector_math PRIVATE ${CMAKE_SOURCE_DIR}/core/src)
set_source_files_properties(test_vector_math.c PROPERTIES COMPILE_OPTIONS "${MSK_VECTOR_MATH_FLAGS}")
