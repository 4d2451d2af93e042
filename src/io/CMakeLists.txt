file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
msvio_add_module(NAME io SOURCES ${sources}
  DEPS msvio::core msvio::sensors opencv_core opencv_imgcodecs yaml-cpp)
