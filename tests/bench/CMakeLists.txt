find_package(benchmark REQUIRED)
# Each bench/*_bench.cc is its own program: speed and memory goals live here, never in tests.
file(GLOB bench_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc")
foreach(src IN LISTS bench_srcs)
  get_filename_component(n ${src} NAME_WE)
  add_executable(${n} ${src})
  target_include_directories(${n} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${n} PRIVATE mugen_capture_lib mugen_preprocess_lib mugen_runtime_lib benchmark::benchmark)
  target_compile_definitions(${n} PRIVATE MUGEN_SHARED_DATA="${MUGEN_SHARED_DATA}"
                                            MUGEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
# The codec comparison's peers: FFV1 (libavcodec) and PNG (libpng).
pkg_check_modules(CODEC_PEERS REQUIRED IMPORTED_TARGET libavcodec libavutil libpng)
target_link_libraries(codec_bench PRIVATE PkgConfig::CODEC_PEERS)
