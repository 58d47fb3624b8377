cmake_minimum_required(VERSION 3.25)
project(normalkit VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(NK_WERROR "Treat warnings as errors" OFF)
option(NK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(NK_NATIVE "Optimise for the build machine (-march=native)" ON)
option(NK_BUILD_TESTS "Build the tests" ON)
option(NK_BUILD_BENCH "Build the benchmarks under bench/" OFF)
option(NK_BUILD_PEERS "Build the peer benchmarks under bench/peers (needs the peers' -dev packages)" OFF)
option(NK_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(meshoptimizer REQUIRED)
# Debian's libtinygltf-dev ships tinygltf compiled as a shared library (libtinygltf.so, with its
# JSON parser and stb inside), so no translation unit of ours defines TINYGLTF_IMPLEMENTATION
# and neither nlohmann-json3-dev nor libstb-dev is needed. tiny_gltf.h is a system header, so
# our warning flags do not apply to it.
find_package(TinyGLTF REQUIRED)

add_library(nk_warnings INTERFACE)
target_compile_options(nk_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(NK_WERROR)
  target_compile_options(nk_warnings INTERFACE -Werror)
endif()
if(NK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(NK_SANITIZE_BUILD)
  # After the build type's flags, so these win: -O1 -g1 compiles in half the time of
  # RelWithDebInfo's -O2 -g (measured: 15.8 against 28.7 s for src/io/obj.cpp), and this build
  # is the longest step of CI; -g1 keeps the line tables the sanitizers' reports need.
  add_compile_options(-O1 -g1)
endif()
# No fused multiply-add contraction: a*b - c*d must round the same whichever operand order the
# source uses, so that flipping a face's winding negates its cross product exactly and results
# do not depend on the compiler's choice of FMA sites.
add_compile_options(-ffp-contract=off)
# sqrt without errno: nothing here reads errno, and with it set the compiler cannot turn the
# per-face loops (src/core/triangle_batch.hpp) into SIMD code. Results are unchanged: sqrt is
# correctly rounded either way.
add_compile_options(-fno-math-errno)
if(NK_NATIVE AND NOT NK_SANITIZE)
  add_compile_options(-march=native)
endif()

# core: geometry only (std + oneTBB)
file(GLOB NK_CORE_SOURCES CONFIGURE_DEPENDS src/core/*.cpp)
add_library(nk_core STATIC ${NK_CORE_SOURCES})
target_include_directories(nk_core PUBLIC include)
target_link_libraries(nk_core PUBLIC TBB::tbb PRIVATE nk_warnings meshoptimizer::meshoptimizer)
# The validation passes stream indices and positions from memory, and on this project's AVX-512
# machines (AMD Zen 5) a loop of 256-bit loads streams them about twice as fast as the 512-bit
# one GCC makes of the same code (measured: 62 MB of indices in 1.3 against 2.8 ms on one thread;
# docs/normals.md, Block buckets). The kernels that compute keep the full width.
if(NK_NATIVE AND NOT NK_SANITIZE AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(src/core/mesh_scan.cpp PROPERTIES COMPILE_OPTIONS -mprefer-vector-width=256)
endif()

# io: file formats
file(GLOB NK_IO_SOURCES CONFIGURE_DEPENDS src/io/*.cpp)
add_library(nk_io STATIC ${NK_IO_SOURCES})
target_link_libraries(nk_io PUBLIC nk_core PRIVATE nk_warnings fmt::fmt tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF)

# generate: analytic shapes with exact normals
file(GLOB NK_GENERATE_SOURCES CONFIGURE_DEPENDS src/generate/*.cpp)
add_library(nk_generate STATIC ${NK_GENERATE_SOURCES})
target_link_libraries(nk_generate PUBLIC nk_core PRIVATE nk_warnings)

# the CLI
file(GLOB NK_APP_SOURCES CONFIGURE_DEPENDS apps/normalkit/*.cpp)
add_executable(normalkit ${NK_APP_SOURCES})
target_link_libraries(normalkit PRIVATE nk_io nk_generate nk_core nk_warnings CLI11::CLI11 fmt::fmt TBB::tbb)
set_target_properties(normalkit PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(NK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(NK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(NK_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
