file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
msvio_add_module(NAME sensors SOURCES ${sources} DEPS msvio::core opencv_core)
