# mugen-capture: camera backends, sync, recorder, daemon, calibration, the virtual studio.
mugen_glob_sources(CAPTURE_SRCS ${CMAKE_CURRENT_SOURCE_DIR})
add_library(mugen_capture_lib STATIC ${CAPTURE_SRCS})
target_include_directories(mugen_capture_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mugen_capture_lib
  PUBLIC mugen_core mugen_gl CLI11::CLI11 ${OpenCV_LIBS} OpenVDB::openvdb PkgConfig::ARAVIS)
# Image decoding for tinygltf (capture/studio/tinygltf_impl.cc) comes from Debian's libstb.
target_include_directories(mugen_capture_lib PRIVATE /usr/include/stb)
target_link_libraries(mugen_capture_lib PUBLIC stb)
add_executable(mugen-capture main.cc)
target_link_libraries(mugen-capture PRIVATE mugen_capture_lib)
# The rig's bundle adjustment (capture/calibrate/bundle.cc) solves on Ceres.
target_link_libraries(mugen_capture_lib PRIVATE Ceres::ceres)
