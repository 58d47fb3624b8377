# libFuzzer targets for the parsers. Configure with clang (scripts/fuzz.sh does):
#   CXX=clang++-14 cmake -S . -B build-fuzz -DNK_BUILD_FUZZ=ON -DNK_BUILD_TESTS=OFF
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "NK_BUILD_FUZZ needs clang (libFuzzer); configure with CXX=clang++-14")
endif()
# Instrument the libraries under test, link the fuzzer driver only into the targets.
target_compile_options(nk_core PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
target_compile_options(nk_io PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
foreach(format obj off ply stl gltf)
  add_executable(nk_fuzz_${format} fuzz_${format}.cpp)
  target_compile_options(nk_fuzz_${format} PRIVATE -fsanitize=fuzzer,address,undefined -g)
  target_link_options(nk_fuzz_${format} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(nk_fuzz_${format} PRIVATE nk_io nk_core fmt::fmt)
  set_target_properties(nk_fuzz_${format} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endforeach()
