# libmskplot: the PNG plots (include/msk/plot.h) shared by the validator and
# the optimizer. Layout in C (src/plot.c); pixels through a thin C++17 OpenCV
# shim behind extern "C" (src/plot_shim.cpp, private header src/canvas.h).
# OpenCV stays private: users see only the C API, but link with the C++
# driver (CMake propagates CXX as a link language of this static library; the
# folders that link it enable CXX).
enable_language(CXX)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(mskplot STATIC src/plot.c src/plot_shim.cpp)
target_include_directories(mskplot
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(mskplot SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(mskplot PUBLIC msk m PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
