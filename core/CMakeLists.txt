# libmsk: every core/src/*.c; CONFIGURE_DEPENDS re-globs at build time so a new
# module file is picked up without re-running cmake by hand.
file(GLOB MSK_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)

add_library(msk STATIC ${MSK_CORE_SOURCES})
target_include_directories(msk
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(msk PUBLIC LibXml2::LibXml2 m OpenMP::OpenMP_C)
# The network evaluator is a hot loop of every later stage (MSK_FAST_FLAGS:
# see the top-level CMakeLists.txt); msk_mlp_check's isfinite stays valid.
set_source_files_properties(src/mlp.c PROPERTIES COMPILE_OPTIONS "${MSK_FAST_FLAGS}")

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
