# mugen-preprocess: reconstruct (segment, carve, mesh, colour), skeleton, link.
mugen_glob_sources(PRE_SRCS ${CMAKE_CURRENT_SOURCE_DIR})
add_library(mugen_preprocess_lib STATIC ${PRE_SRCS})
target_include_directories(mugen_preprocess_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mugen_preprocess_lib
  PUBLIC mugen_core mugen_gl CLI11::CLI11 ${OpenCV_LIBS} OpenVDB::openvdb CGAL::CGAL TBB::tbb)
add_executable(mugen-preprocess main.cc)
target_link_libraries(mugen-preprocess PRIVATE mugen_preprocess_lib)
