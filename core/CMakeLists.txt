# libmsk: every core/src/*.c; CONFIGURE_DEPENDS re-globs at build time so a new
# module file is picked up without re-running cmake by hand.
file(GLOB MSK_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)

add_library(msk STATIC ${MSK_CORE_SOURCES})
target_include_directories(msk
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(msk PUBLIC LibXml2::LibXml2 m OpenMP::OpenMP_C)
