# libmugen_core: the data model and file formats every stage shares. No devices, no GL.
mugen_glob_sources(CORE_SRCS ${CMAKE_CURRENT_SOURCE_DIR} EXCLUDE gl)
add_library(mugen_core STATIC ${CORE_SRCS})
target_include_directories(mugen_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mugen_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog TBB::tbb Threads::Threads
  PRIVATE ${OpenCV_LIBS} PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB)
target_include_directories(mugen_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# libmugen_gl: EGL offscreen and GLFW windowed contexts, shaders, mesh upload.
mugen_glob_sources(GL_SRCS ${CMAKE_CURRENT_SOURCE_DIR}/gl)
if(NOT GL_SRCS)
  set(GL_SRCS ${CMAKE_CURRENT_SOURCE_DIR}/gl/gl_placeholder.cc)
endif()
add_library(mugen_gl STATIC ${GL_SRCS})
target_link_libraries(mugen_gl PUBLIC mugen_core OpenGL::OpenGL OpenGL::EGL glfw glm::glm)
target_compile_definitions(mugen_gl PUBLIC GLM_FORCE_RADIANS GL_GLEXT_PROTOTYPES)
