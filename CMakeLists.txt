cmake_minimum_required(VERSION 3.25)
project(tcrl VERSION 0.16.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(TCRL_NATIVE "Optimise for this machine's CPU (-march=native); turn off for portable images" ON)
# libxsmm's JIT kernels multiply the nets' small matrices 1.5-2x faster than Eigen
# (bench/RESULTS.md); Debian packages it for amd64 only, so elsewhere Eigen does it all.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(TCRL_LIBXSMM_DEFAULT ON)
else()
  set(TCRL_LIBXSMM_DEFAULT OFF)
endif()
option(TCRL_LIBXSMM "Multiply with libxsmm's JIT kernels (libxsmm-dev); off: Eigen only" ${TCRL_LIBXSMM_DEFAULT})
option(TCRL_BUILD_TESTS "Build the tests" ON)
option(TCRL_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; scripts/fuzz.sh)" OFF)
set(TCRL_SANITIZE "" CACHE STRING
    "Sanitizers to build with: address,undefined or thread (scripts/sanitize.sh); empty for none")

add_compile_options(-Wall -Wextra -Wpedantic)
# GCC 12 reports false positives inside its own AVX-512 intrinsics as Eigen uses them.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-maybe-uninitialized)
endif()
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3)
endif()
if(TCRL_NATIVE)
  add_compile_options(-march=native)
endif()
if(TCRL_SANITIZE)
  # Any report fails the run: UBSan does not recover, ASan and TSan stop at the first.
  add_compile_options(-fsanitize=${TCRL_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-uninitialized)  # the same AVX-512 intrinsics false positives, instrumented
  endif()
  add_link_options(-fsanitize=${TCRL_SANITIZE})
endif()
if(TCRL_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for the fuzzer in every library
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(cppzmq REQUIRED)
find_package(spdlog REQUIRED)
find_package(ZLIB REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
# tcrl-fmu: FMU archives, their XML, map files and reward formulas. Debian's libzip CMake
# package also wants libzip's command-line tools; pkg-config needs only the library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET GLOBAL libzip)
find_package(pugixml REQUIRED)
find_package(muparser REQUIRED)
find_package(tomlplusplus REQUIRED)
if(TCRL_LIBXSMM)
  # Debian ships libxsmm as static archives; libxsmm.a refers to BLAS symbols for the large
  # products tcrl never hands it, which libxsmmnoblas.a stubs out: it must come after.
  find_path(LIBXSMM_INCLUDE_DIR libxsmm.h REQUIRED)
  find_library(LIBXSMM_LIBRARY xsmm REQUIRED)
  find_library(LIBXSMM_NOBLAS_LIBRARY xsmmnoblas REQUIRED)
  find_package(Threads REQUIRED)
  add_library(tcrl_libxsmm INTERFACE)
  target_include_directories(tcrl_libxsmm INTERFACE ${LIBXSMM_INCLUDE_DIR})
  target_link_libraries(tcrl_libxsmm INTERFACE ${LIBXSMM_LIBRARY} ${LIBXSMM_NOBLAS_LIBRARY} Threads::Threads ${CMAKE_DL_LIBS} m)
  message(STATUS "Multiplying with libxsmm: ${LIBXSMM_LIBRARY}")
endif()

add_subdirectory(proto)
add_subdirectory(envs)
add_subdirectory(server)
add_subdirectory(clients)
add_subdirectory(bench)

if(TCRL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(TCRL_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  add_subdirectory(tests)
endif()
