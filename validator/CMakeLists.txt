# validator: the static audit and reports in C (validator_audit, also linked
# by tests); shims for Simbody and OpenCV are added beside it.
add_library(validator_audit STATIC audit.c report.c)
target_include_directories(validator_audit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(validator_audit PUBLIC msk OpenMP::OpenMP_C)

add_executable(validator main.c)
target_link_libraries(validator PRIVATE validator_audit msk OpenMP::OpenMP_C)
