cmake_minimum_required(VERSION 3.25)

# C only for now; C++17 is enabled by the folders that need it (the Simbody
# shim of the validator, the OpenCV shim of plots/) with enable_language(CXX).
project(morphosim VERSION 0.1.0 LANGUAGES C)

option(MSK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MSK_FUZZ "Build libFuzzer targets (requires clang)" OFF)
# The hot numeric files (network evaluator, training kernel) are compiled for
# speed with the floating-point licences they are written for (no NaN/Inf or
# signed-zero logic, reassociation tolerated). MSK_NATIVE adds -march=MSK_ARCH
# (default native, the build machine); MSK_ARCH=x86-64-v3 builds for any
# AVX2 + FMA CPU, x86-64-v4 for AVX-512 (bench/bench_arch.sh compares them).
# Turn MSK_NATIVE off for binaries that must run on any x86-64 CPU (SSE2).
# valgrind cannot run AVX-512 code: a valgrind build needs MSK_ARCH=x86-64-v3
# (AVX2 runs) or MSK_NATIVE=OFF.
option(MSK_NATIVE "Compile the hot numeric code with -march=MSK_ARCH" ON)
set(MSK_ARCH "native" CACHE STRING
    "-march= of the hot numeric code when MSK_NATIVE is ON (native, x86-64-v3, x86-64-v4, znver3, ...)")
set(MSK_FAST_FLAGS -O3 -fno-math-errno -fno-trapping-math -fassociative-math
    -fno-signed-zeros -ffp-contract=fast -fopenmp-simd)
if(MSK_NATIVE)
  include(CheckCCompilerFlag)
  check_c_compiler_flag("-march=${MSK_ARCH}" MSK_ARCH_SUPPORTED_${MSK_ARCH})
  if(NOT MSK_ARCH_SUPPORTED_${MSK_ARCH})
    message(FATAL_ERROR "MSK_ARCH=${MSK_ARCH}: the compiler does not accept -march=${MSK_ARCH}")
  endif()
  list(APPEND MSK_FAST_FLAGS -march=${MSK_ARCH})
  message(STATUS "MSK_FAST_FLAGS: -march=${MSK_ARCH}")
else()
  message(STATUS "MSK_FAST_FLAGS: no -march (the compiler's default target)")
endif()
# The branch-free libm replacements (core/src/vector_math.h) and the code
# that calls them: the hot flags without -fassociative-math, which would
# fold their exact range reductions ((x - k hi) - k lo) and e.g. 2^k p +
# (2^k - 1) into forms that lose the low bits. No loop there needs it: they
# vectorise over independent lanes, without reductions.
set(MSK_VECTOR_MATH_FLAGS ${MSK_FAST_FLAGS})
list(REMOVE_ITEM MSK_VECTOR_MATH_FLAGS -fassociative-math)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Release by default, with -O2 -g so profiles and crash reports stay readable.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  set_property(CACHE CMAKE_BUILD_TYPE PROPERTY STRINGS Debug Release RelWithDebInfo MinSizeRel)
endif()
foreach(lang C CXX)
  # Only replace CMake's own default, never a value the user passed.
  if("${CMAKE_${lang}_FLAGS_RELEASE}" STREQUAL "-O3 -DNDEBUG" OR
     NOT DEFINED CMAKE_${lang}_FLAGS_RELEASE)
    set(CMAKE_${lang}_FLAGS_RELEASE "-O2 -g -DNDEBUG" CACHE STRING
        "Flags used by the compiler during release builds." FORCE)
  endif()
endforeach()

add_compile_options(-Wall -Wextra)
add_compile_definitions(MSK_VERSION="${PROJECT_VERSION}")

if(MSK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(MSK_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MSK_FUZZ needs clang: configure with -DCMAKE_C_COMPILER=clang")
  endif()
  # Coverage instrumentation everywhere; only the fuzz targets link libFuzzer's
  # main (tests/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Shared read-only data (models, OpenSim reference numbers) for the tests:
# -DMSK_SHARED=..., else the environment's MSK_SHARED at configure time, else
# ../shared beside the repository. Relative paths are relative to the repo root.
if(NOT DEFINED MSK_SHARED)
  if(DEFINED ENV{MSK_SHARED} AND NOT "$ENV{MSK_SHARED}" STREQUAL "")
    set(MSK_SHARED "$ENV{MSK_SHARED}")
  else()
    set(MSK_SHARED "../shared")
  endif()
endif()
get_filename_component(MSK_SHARED "${MSK_SHARED}" ABSOLUTE BASE_DIR "${CMAKE_SOURCE_DIR}")
message(STATUS "MSK_SHARED: ${MSK_SHARED}")

find_package(LibXml2 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS C)
# HDF5 (serial) is for the datasets and weights of the sampler run / trainer
# stages; found here so a missing package fails at configure time, linked only
# by the targets that use it.
set(HDF5_PREFER_PARALLEL OFF)
find_package(HDF5 REQUIRED COMPONENTS C)
# MPI (OpenMPI from Debian) for `mpirun -n N sampler run` / `trainer run`:
# ranks share the chunks or muscles; HDF5 stays serial (rank 0 writes the
# dataset, each rank its own weight files). Default ON when MPI is found.
find_package(MPI COMPONENTS C QUIET)
option(MSK_MPI "Build the sampler and the trainer with MPI" ${MPI_C_FOUND})
if(MSK_MPI AND NOT MPI_C_FOUND)
  find_package(MPI REQUIRED COMPONENTS C)
endif()
message(STATUS "MSK_MPI: ${MSK_MPI}")

enable_testing()

# Libraries first (core, plots), then the programs that stand on them; a
# program never links another program's code.
add_subdirectory(core)
add_subdirectory(plots)
add_subdirectory(sampler)
add_subdirectory(trainer)
add_subdirectory(validator)
add_subdirectory(optimizer)
add_subdirectory(morphosim)
add_subdirectory(tests)
add_subdirectory(bench)
