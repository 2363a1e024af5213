# validator: the static audit and reports in C (validator_audit, also linked
# by tests); the Simbody shim is added beside it. The plots are libmskplot
# (plots/), a library, not validator code.
add_library(validator_audit STATIC audit.c report.c common.c)
target_include_directories(validator_audit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(validator_audit PUBLIC msk OpenMP::OpenMP_C)

# The report's figures draw through libmskplot (OpenCV shim in C++, so the
# validator links with the C++ driver).
enable_language(CXX)

add_executable(validator main.c figures.c)
target_link_libraries(validator PRIVATE validator_audit mskplot msk OpenMP::OpenMP_C)

# validator_core: the model as a Simbody 3.7 multibody system (simbody_shim.h),
# a thin extern "C" C++17 shim. Debian's Simbody was built without NDEBUG, so
# the shim is compiled with -UNDEBUG: with NDEBUG its inline header code
# disagrees with the library and crashes. Simbody's headers need C++14/17, not
# C++20. The imported SimTK targets give the include directory (as SYSTEM).
enable_language(CXX)
find_package(Simbody REQUIRED CONFIG)
add_library(validator_core STATIC simbody_shim.cpp)
target_include_directories(validator_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(validator_core PRIVATE -UNDEBUG)
set_target_properties(validator_core PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON
                      CXX_EXTENSIONS OFF)
target_link_libraries(validator_core PUBLIC msk PRIVATE SimTKsimbody SimTKmath SimTKcommon)

# validator_audit also holds the dynamic audit (dynamics.c, issue 5): De Groote
# 2016 muscle-tendon dynamics along the motions, integrated with core's CVODES
# wrapper (msk/ode.h: BDF, banded direct linear solver; libmsk links
# SUNDIALS), and its plots through libmskplot (so users of validator_audit
# link with the C++ driver).
target_sources(validator_audit PRIVATE dynamics.c)
target_link_libraries(validator_audit PUBLIC mskplot)

# validator_audit also holds the skeleton audit (skeleton.c, issue 5 part 2):
# forward dynamics of the Simbody skeleton (validator_core) with the muscles,
# msk/ode.h with a dense direct solver.
target_sources(validator_audit PRIVATE skeleton.c)
target_link_libraries(validator_audit PUBLIC validator_core)

# validator_audit also holds the contact audit (contact_audit.c, issue 13):
# the sprint with foot-ground contact, free pelvis and arm actuators on core's
# msk_skeleton (no Simbody), on the generic and the paper's optimised bodies.
target_sources(validator_audit PRIVATE contact_audit.c)
