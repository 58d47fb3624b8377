# Benchmarks: Google Benchmark programs for normalkit alone, and (NK_BUILD_PEERS) the
# side-by-side programs that run normalkit and the libraries people would use instead.

find_package(benchmark REQUIRED)

add_executable(nk_normals_bench normals_bench.cpp)
target_link_libraries(nk_normals_bench PRIVATE nk_generate nk_core nk_warnings TBB::tbb benchmark::benchmark)
set_target_properties(nk_normals_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# How fast a vertex-normal scatter can be at all: plain loops beside nk::vertex_normals.
add_executable(nk_scatter_bound_bench scatter_bound_bench.cpp)
target_link_libraries(nk_scatter_bound_bench PRIVATE nk_generate nk_core nk_warnings TBB::tbb benchmark::benchmark meshoptimizer::meshoptimizer)
set_target_properties(nk_scatter_bound_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Vertex splitting and orientation repair, with meshoptimizer's remap as the oracle.
add_executable(nk_gpu_output_bench gpu_output_bench.cpp)
target_link_libraries(nk_gpu_output_bench PRIVATE nk_generate nk_core nk_warnings TBB::tbb benchmark::benchmark
                      meshoptimizer::meshoptimizer)
set_target_properties(nk_gpu_output_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(NK_BUILD_PEERS)
  add_subdirectory(peers)
endif()
