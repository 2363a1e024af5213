file(GLOB SAMPLER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_executable(sampler ${SAMPLER_SOURCES})
target_link_libraries(sampler PRIVATE msk)
