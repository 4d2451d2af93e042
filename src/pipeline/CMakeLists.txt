file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
msvio_add_module(NAME pipeline SOURCES ${sources}
  DEPS msvio::core msvio::sensors msvio::io msvio::imu msvio::frontend msvio::init msvio::backend msvio::odom
    msvio::selection)
