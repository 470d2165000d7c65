# mugen-runtime: player, stereo renderer, HID input, touch.
mugen_glob_sources(RT_SRCS ${CMAKE_CURRENT_SOURCE_DIR})
add_library(mugen_runtime_lib STATIC ${RT_SRCS})
target_include_directories(mugen_runtime_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mugen_runtime_lib
  PUBLIC mugen_core mugen_gl CLI11::CLI11 ${OpenCV_LIBS} PkgConfig::HIDAPI PkgConfig::LIBUSB
  PRIVATE CGAL::CGAL)  # CGAL headers only in runtime/touch/surface_query.cc
add_executable(mugen-runtime main.cc)
target_link_libraries(mugen-runtime PRIVATE mugen_runtime_lib)
