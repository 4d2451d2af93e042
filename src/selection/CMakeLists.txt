file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
msvio_add_module(NAME selection SOURCES ${sources} DEPS msvio::core msvio::sensors msvio::imu msvio::backend msvio::io)
