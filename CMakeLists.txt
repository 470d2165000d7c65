cmake_minimum_required(VERSION 3.25)
project(mugen VERSION 0.1.0 LANGUAGES C CXX)

# Release unless told otherwise: the preprocessor and the renderer are useless in Debug.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# ccache where the machine has it (developers' worktrees share one cache; CI has none).
find_program(MUGEN_CCACHE ccache)
if(MUGEN_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${MUGEN_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${MUGEN_CCACHE})
endif()

option(MUGEN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MUGEN_BUILD_TESTS "Build the tests" ON)
option(MUGEN_BUILD_BENCH "Build the benchmarks" ON)

if(MUGEN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-deprecated-declarations)

# Before OpenVDB's FindTBB is on the module path: Ceres's SuiteSparse loads TBB's own config.
find_package(Ceres 2.1 REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio features2d)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(OpenVDB REQUIRED)
find_package(CGAL REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(glfw3 REQUIRED)
find_package(glm REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
pkg_check_modules(HIDAPI REQUIRED IMPORTED_TARGET hidapi-hidraw)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(ZLIB REQUIRED)

# Where the third-party test data lives (tests skip with a message when absent).
set(MUGEN_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Shared test data folder")

# mugen_add_library(NAME DIR [DEPS ...]): every .cc below DIR except main.cc and except
# sub-folders that are libraries of their own (listed in EXCLUDE).
function(mugen_glob_sources out dir)
  cmake_parse_arguments(ARG "" "" "EXCLUDE" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS "${dir}/*.cc")
  list(FILTER srcs EXCLUDE REGEX "/main\\.cc$")
  foreach(ex IN LISTS ARG_EXCLUDE)
    list(FILTER srcs EXCLUDE REGEX "^${dir}/${ex}/")
  endforeach()
  set(${out} ${srcs} PARENT_SCOPE)
endfunction()

add_subdirectory(core)
add_subdirectory(capture)
add_subdirectory(preprocess)
add_subdirectory(runtime)

if(MUGEN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
