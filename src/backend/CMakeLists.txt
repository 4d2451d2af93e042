file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/factors/*.cpp)
msvio_add_module(NAME backend SOURCES ${sources} DEPS msvio::core msvio::imu Ceres::ceres)
