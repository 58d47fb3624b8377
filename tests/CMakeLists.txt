find_package(GTest REQUIRED)
include(GoogleTest)

# Tests find real data in ../shared/data beside the checkout; they skip when it is absent.
get_filename_component(NK_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)

# One test program per folder, mirroring src/: tests/core, tests/io, tests/apps.
foreach(part core io apps)
  file(GLOB sources CONFIGURE_DEPENDS ${part}/*.cpp)
  if(sources)
    add_executable(nk_${part}_tests ${sources} support/test_support.cpp)
    target_include_directories(nk_${part}_tests PRIVATE support)
    # The library's warning flags, errors under CI (NK_WERROR). GCC 12 warns about members left
    # out of designated initializers, which is how the tests set the options they vary.
    target_compile_options(nk_${part}_tests PRIVATE -Wno-missing-field-initializers)
    target_link_libraries(nk_${part}_tests PRIVATE nk_io nk_generate nk_core nk_warnings GTest::gtest_main GTest::gmock fmt::fmt TBB::tbb tinyobjloader::tinyobjloader)
    target_compile_definitions(nk_${part}_tests PRIVATE
      NK_SHARED_DATA="${NK_SHARED_DATA}"
      NK_CLI="$<TARGET_FILE:normalkit>"
      NK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    add_dependencies(nk_${part}_tests normalkit)
    gtest_discover_tests(nk_${part}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
endforeach()

# Cross-checks against other libraries, built only when they are installed.
add_subdirectory(optional)
