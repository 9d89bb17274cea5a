cmake_minimum_required(VERSION 3.25)
project(tcrl VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(TCRL_NATIVE "Optimise for this machine's CPU (-march=native); turn off for portable images" ON)
option(TCRL_BUILD_TESTS "Build the tests" ON)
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

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(cppzmq REQUIRED)
find_package(spdlog REQUIRED)
find_package(ZLIB REQUIRED)

add_subdirectory(proto)
add_subdirectory(envs)
add_subdirectory(server)
add_subdirectory(clients)
add_subdirectory(bench)

if(TCRL_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  add_subdirectory(tests)
endif()
