file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
msvio_add_module(NAME init SOURCES ${sources}
  DEPS msvio::core msvio::imu Ceres::ceres opencv_core opencv_calib3d)
