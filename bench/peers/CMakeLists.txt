# Side-by-side programs, one per library, so that each builds only if its library is installed
# and a plain build needs none of them. scripts/bench-peers.sh runs them all and writes
# docs/benchmarks.md; scripts/install-peers.sh installs the Debian packages.
#
# Every program reads the same raw mesh files (harness.hpp) and prints the same result lines.

function(nk_peer_program name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE nk_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/peers)
endfunction()

# The mesh set everybody reads, the memory-traffic floor and the report need nothing but normalkit.
# make_meshes writes the OBJ and GLB inputs of the file-to-file comparison with nk::write_mesh.
nk_peer_program(nk_peer_meshes make_meshes.cpp)
target_link_libraries(nk_peer_meshes PRIVATE nk_io nk_generate nk_core)

nk_peer_program(nk_peer_floor floor.cpp)
target_link_libraries(nk_peer_floor PRIVATE TBB::tbb)
# The floor must be the fastest streaming loop there is. With -march=native on an AVX-512 machine
# GCC makes 512-bit loops of it, which here (AMD Zen 5, 2 vCPUs) stream 1.7-1.9 ms for the 5.2 M
# sphere on two threads against 1.30 ms for 256-bit ones (128-bit: 1.69-1.76); measured
# 2026-12-25, bench/peers/benchmarks-intro.md.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_options(nk_peer_floor PRIVATE -mprefer-vector-width=256)
endif()

nk_peer_program(nk_peer_report report.cpp)

# normalkit's own numbers. Corner normals are measured when the core implements them.
nk_peer_program(nk_peer_normalkit normalkit_peer.cpp)
target_link_libraries(nk_peer_normalkit PRIVATE nk_core TBB::tbb)
file(GLOB nk_core_sources ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
set(nk_have_corners OFF)
foreach(source ${nk_core_sources})
  file(STRINGS ${source} definitions REGEX "corner_normals\\(")
  if(definitions AND EXISTS ${PROJECT_SOURCE_DIR}/include/normalkit/corners.hpp)
    set(nk_have_corners ON)
  endif()
endforeach()
if(nk_have_corners)
  target_compile_definitions(nk_peer_normalkit PRIVATE NK_BENCH_HAVE_CORNERS=1)
endif()
message(STATUS "bench/peers: normalkit corner normals ${nk_have_corners}")

find_package(OpenMesh CONFIG QUIET)
if(TARGET OpenMeshCore)
  nk_peer_program(nk_peer_openmesh openmesh_peer.cpp)
  target_link_libraries(nk_peer_openmesh PRIVATE OpenMeshCore)
endif()

find_package(CGAL CONFIG QUIET)
if(TARGET CGAL::CGAL)
  nk_peer_program(nk_peer_cgal cgal_peer.cpp)
  target_link_libraries(nk_peer_cgal PRIVATE CGAL::CGAL)
endif()

# Debian's Open3DConfig names Eigen3::Eigen and fmt::fmt without looking for them itself.
find_package(Eigen3 CONFIG QUIET)
if(TARGET Eigen3::Eigen)
  find_package(Open3D CONFIG QUIET)
endif()
# libigl is not packaged in Debian 12: its per_corner_normals, written from its documentation.
if(TARGET Eigen3::Eigen)
  nk_peer_program(nk_peer_igl_style igl_style_peer.cpp)
  target_link_libraries(nk_peer_igl_style PRIVATE Eigen3::Eigen)
endif()
if(TARGET Open3D::Open3D)
  nk_peer_program(nk_peer_open3d open3d_peer.cpp)
  target_link_libraries(nk_peer_open3d PRIVATE Open3D::Open3D)
  nk_peer_program(nk_peer_open3d_file open3d_file.cpp)
  target_link_libraries(nk_peer_open3d_file PRIVATE Open3D::Open3D)
endif()

find_package(assimp CONFIG QUIET)
if(TARGET assimp::assimp)
  nk_peer_program(nk_peer_assimp assimp_peer.cpp)
  target_link_libraries(nk_peer_assimp PRIVATE assimp::assimp)
endif()

foreach(peer openmesh cgal open3d assimp igl_style)
  if(TARGET nk_peer_${peer})
    message(STATUS "bench/peers: ${peer} found")
  else()
    message(STATUS "bench/peers: ${peer} not found, skipped (scripts/install-peers.sh installs it)")
  endif()
endforeach()
