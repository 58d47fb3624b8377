# Optional cross-checks against other libraries: each is built only when its library is
# installed (Debian: libopenmesh-dev), so a machine without it still builds every other test.
# Added from tests/CMakeLists.txt with add_subdirectory(optional).
find_package(OpenMesh QUIET)
if(TARGET OpenMeshCore)
  add_executable(nk_openmesh_tests openmesh_crosscheck_test.cpp ../support/test_support.cpp)
  target_include_directories(nk_openmesh_tests PRIVATE ../support ../core)
  # Without the project's warning flags: OpenMesh's headers, instantiated here, trip GCC's
  # -Wmaybe-uninitialized in the sanitizer build, and that is not our code to fix.
  target_link_libraries(nk_openmesh_tests PRIVATE nk_io nk_generate nk_core OpenMeshCore GTest::gtest_main TBB::tbb)
  target_compile_definitions(nk_openmesh_tests PRIVATE NK_SHARED_DATA="${NK_SHARED_DATA}")
  gtest_discover_tests(nk_openmesh_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
else()
  message(STATUS "OpenMesh not found: nk_openmesh_tests is not built")
endif()
