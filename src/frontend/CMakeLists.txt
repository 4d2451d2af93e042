file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
msvio_add_module(NAME frontend SOURCES ${sources}
  DEPS msvio::core msvio::sensors opencv_core opencv_imgproc opencv_video opencv_calib3d opencv_features2d)
# sqrt without errno lets the Shi-Tomasi response loop vectorize; results are unchanged.
if(TARGET msvio_frontend)
  target_compile_options(msvio_frontend PRIVATE -fno-math-errno)
endif()
