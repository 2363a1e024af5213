# libmsk: every core/src/*.c; CONFIGURE_DEPENDS re-globs at build time so a new
# module file is picked up without re-running cmake by hand.
file(GLOB MSK_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)

add_library(msk STATIC ${MSK_CORE_SOURCES})
target_include_directories(msk
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(msk PUBLIC LibXml2::LibXml2 m OpenMP::OpenMP_C)
# The network evaluators (one network; eight side by side) and the
# skeleton's two passes (values; 24-lane tangents) are hot loops of every later stage (MSK_FAST_FLAGS: see the
# top-level CMakeLists.txt); msk_mlp_check's isfinite stays valid.
set_source_files_properties(src/mlp.c src/mlp_group.c src/skeleton_value.c src/skeleton_tangent.c
                            src/muscle_point_value.c src/muscle_point_tangent.c
                            PROPERTIES COMPILE_OPTIONS "${MSK_FAST_FLAGS}")
# The muscles' vectorised value path: vector_math.h's range reductions need
# the hot flags without reassociation (MSK_VECTOR_MATH_FLAGS, top level).
set_source_files_properties(src/muscle_point_vector.c
                            PROPERTIES COMPILE_OPTIONS "${MSK_VECTOR_MATH_FLAGS}")

# dataset.c: serial HDF5 (the top level sets HDF5_PREFER_PARALLEL OFF; found
# again here so core/ states its own dependency). The headers stay private:
# msk/dataset.h does not include hdf5.h.
find_package(HDF5 REQUIRED COMPONENTS C)
if(TARGET hdf5::hdf5)
  target_link_libraries(msk PRIVATE hdf5::hdf5)
else()
  target_include_directories(msk PRIVATE ${HDF5_C_INCLUDE_DIRS})
  target_compile_definitions(msk PRIVATE ${HDF5_C_DEFINITIONS})
  target_link_libraries(msk PRIVATE ${HDF5_C_LIBRARIES})
endif()

# ode.c: the CVODES integrator (SUNDIALS 6: BDF, Newton, dense or banded
# direct linear solver) that the validator's audits and the optimizer share.
# Private: msk/ode.h shows no SUNDIALS type, so users need only libmsk.
find_package(SUNDIALS 6 REQUIRED CONFIG)
target_link_libraries(msk PRIVATE
  SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared
  SUNDIALS::sunmatrixband_shared SUNDIALS::sunlinsolband_shared
  SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)
