find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per source folder (tests/core, tests/capture, ...): every *_test.cc below it.
# Tests find the shared third-party data through MUGEN_SHARED_DATA and skip when it is absent;
# they find the built programs through MUGEN_BIN_DIR.
function(mugen_add_test_binary name dir)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cc")
  if(NOT srcs)
    return()
  endif()
  add_executable(${name} ${srcs} ${CMAKE_CURRENT_SOURCE_DIR}/support/test_support.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    MUGEN_SHARED_DATA="${MUGEN_SHARED_DATA}"
    MUGEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MUGEN_BIN_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS "${dir}" TIMEOUT 1200)
endfunction()

mugen_add_test_binary(test_core core mugen_core ${OpenCV_LIBS})
mugen_add_test_binary(test_gl gl mugen_gl ${OpenCV_LIBS})
mugen_add_test_binary(test_capture capture mugen_capture_lib)
mugen_add_test_binary(test_preprocess preprocess mugen_preprocess_lib mugen_capture_lib)
mugen_add_test_binary(test_runtime runtime mugen_runtime_lib)
# After the discovered tests: ordering and fixtures for the slow shared cases.
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/schedule.cmake)

if(MUGEN_BUILD_BENCH)
  add_subdirectory(bench)
  add_subdirectory(soak)
endif()
