# Soak runs (docs/reliability.md, "Soak runs"): long programs kept out of CTest, run by
# `make soak-runtime` and `make soak-daemon`.
add_executable(runtime_soak runtime_soak.cc)
target_include_directories(runtime_soak PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(runtime_soak PRIVATE mugen_runtime_lib)
add_executable(daemon_soak daemon_soak.cc)
target_include_directories(daemon_soak PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(daemon_soak PRIVATE mugen_capture_lib)
target_compile_definitions(daemon_soak PRIVATE MUGEN_BIN_DIR="${PROJECT_BINARY_DIR}")
