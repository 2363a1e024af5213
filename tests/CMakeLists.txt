# Tests, registered with ctest. Every test gets MSK_SHARED (the shared,
# read-only data: models and OpenSim reference numbers) in its environment.

set(MSK_REFERENCE_TOLERANCE 1e-10 CACHE STRING
    "Largest |native - OpenSim 4.3| accepted for lengths and moment arms (m)")

function(msk_c_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE msk)
  add_test(NAME ${name} COMMAND ${name})
endfunction()

msk_c_test(test_error)
msk_c_test(test_tsv)

add_executable(tsv_compare tsv_compare.c)
target_link_libraries(tsv_compare PRIVATE msk)

find_program(BASH bash REQUIRED)

add_test(NAME sampler_cli
         COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/sampler_cli.sh $<TARGET_FILE:sampler>)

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

# The scaler and writer against OpenSim's ScaleTool, through the geometry.
foreach(case 12 14)
  add_test(NAME scale_reference_case${case}
           COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/scale_reference.sh
                   $<TARGET_FILE:sampler> $<TARGET_FILE:tsv_compare>
                   ${case} ${MSK_REFERENCE_TOLERANCE})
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
