# The libFuzzer harnesses: a project of its own, built with clang (the product stays on GCC),
# from only the sources the harnesses reach. `make fuzz` configures it into build-fuzz:
#   cmake -S tests/fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14
# Every tests/fuzz/<name>_fuzz.cc is one harness, <name>_fuzz, with its seed corpus in
# corpus/<name>/ (written by make_corpus, from the project's own writers).
cmake_minimum_required(VERSION 3.25)
project(mugen_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE None)
endif()
find_program(MUGEN_CCACHE ccache)
if(MUGEN_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${MUGEN_CCACHE})
endif()

get_filename_component(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(SAN -fsanitize=address,undefined -fno-sanitize-recover=undefined)
add_compile_options(-O1 -g1 -fno-omit-frame-pointer ${SAN} -fsanitize=fuzzer-no-link
                    -Wall -Wno-unused-parameter -Wno-deprecated-declarations)
add_link_options(${SAN})

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(ZLIB REQUIRED)

# core: the formats (no GL).
file(GLOB CORE_SRCS CONFIGURE_DEPENDS ${ROOT}/core/*.cc)
add_library(fuzz_core STATIC ${CORE_SRCS})
target_include_directories(fuzz_core PUBLIC ${ROOT})
target_include_directories(fuzz_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(fuzz_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog TBB::tbb
                      Threads::Threads ${OpenCV_LIBS} PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB)

# The readers of the stages that the harnesses reach, and nothing else of them.
add_library(fuzz_readers STATIC
  ${ROOT}/capture/daemon/protocol.cc
  ${ROOT}/capture/config/studio_config.cc
  ${ROOT}/preprocess/reconstruct/config.cc
  ${ROOT}/runtime/runtime_config.cc
  ${ROOT}/runtime/render/stereo.cc
  ${ROOT}/runtime/input/input_config.cc
  ${ROOT}/runtime/input/device.cc
  ${ROOT}/runtime/input/replay.cc
  ${ROOT}/runtime/input/hydra/hydra.cc
  ${ROOT}/runtime/input/pen/pen.cc
  ${ROOT}/runtime/input/glove/glove.cc
  ${ROOT}/runtime/input/spacemouse/spacemouse.cc)
target_link_libraries(fuzz_readers PUBLIC fuzz_core)

# The glTF actor loader (tinygltf, with Debian's stb for images).
add_library(fuzz_gltf STATIC
  ${ROOT}/capture/studio/gltf_read.cc
  ${ROOT}/capture/studio/tinygltf_impl.cc
  ${ROOT}/capture/studio/gltf_actor.cc
  ${ROOT}/capture/studio/animation.cc
  ${ROOT}/capture/studio/placement.cc
  ${ROOT}/capture/studio/skinning.cc)
target_include_directories(fuzz_gltf PRIVATE /usr/include/stb)
target_link_libraries(fuzz_gltf PUBLIC fuzz_core stb)

file(GLOB HARNESSES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cc)
foreach(src IN LISTS HARNESSES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE fuzz_gltf fuzz_readers)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()

# Writes the seed corpora (corpus/<name>/) with the project's writers; built only when asked for
# (`make fuzz-corpus`), so that CI's fuzz build is the harnesses alone.
add_executable(make_corpus EXCLUDE_FROM_ALL make_corpus.cc)
target_link_libraries(make_corpus PRIVATE fuzz_gltf fuzz_readers)
