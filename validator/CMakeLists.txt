# validator: the static audit and reports in C (validator_audit, also linked
# by tests); shims for Simbody and OpenCV are added beside it.
add_library(validator_audit STATIC audit.c report.c)
target_include_directories(validator_audit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(validator_audit PUBLIC msk OpenMP::OpenMP_C)

add_executable(validator main.c)
target_link_libraries(validator PRIVATE validator_audit msk OpenMP::OpenMP_C)

# validator_plot: the PNG plots (plot.h). Layout in C (plot.c), pixels through
# a thin C++17 OpenCV shim (plot_shim.cpp).
enable_language(CXX)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(validator_plot STATIC plot.c plot_shim.cpp)
target_include_directories(validator_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(validator_plot SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(validator_plot PUBLIC msk m PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
