# optimizer: optimisation problems on the vetted networks (issue 6: joint
# torque capacity). optimizer_core holds the NLP layer (nlp.c: blocks,
# sparse Jacobians, Ipopt driver, finite-difference check), the vetted.json
# reader and the capacity problem; the tests and bench link it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

add_library(optimizer_core STATIC nlp.c predict_stall.c vetted.c capacity.c capacity_cmd.c capacity_paper.c muscle_params.c dynamics_cmd.c
                           muscles_cmd.c table_io.c predict.c predict_guess.c
                           predict_run.c predict_kkt.c predict_output.c predict_report.c table1.c table1_report.c table1_capacity.c predict_forward.c
                           mumps_order.c)
target_include_directories(optimizer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# predict_report.c draws through libmskplot (OpenCV shim in C++): users of
# optimizer_core link with the C++ driver.
enable_language(CXX)
# mumps_order.c stands between Ipopt and MUMPS (it hands each call on to
# Ipopt's sequential MUMPS through dlsym) and seeds Scotch.
find_library(SCOTCH_LIBRARY NAMES scotch REQUIRED)
find_library(DMUMPS_SEQ_LIBRARY NAMES dmumps_seq REQUIRED)
target_link_libraries(optimizer_core PUBLIC msk mskplot PkgConfig::IPOPT ${DMUMPS_SEQ_LIBRARY} ${SCOTCH_LIBRARY}
                      ${CMAKE_DL_LIBS} m)

# The command draws its plots through libmskplot (plots/; OpenCV shim in
# C++: linked with the C++ driver). Libraries only, never the validator's code.
enable_language(CXX)
add_executable(optimizer main.c)
target_link_libraries(optimizer PRIVATE optimizer_core mskplot msk)
