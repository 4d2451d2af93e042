file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
msvio_add_module(NAME aux SOURCES ${sources} DEPS msvio::core msvio::imu msvio::frontend)
