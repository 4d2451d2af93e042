file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
msvio_add_module(NAME sim SOURCES ${sources}
  DEPS msvio::core msvio::sensors msvio::io opencv_core opencv_imgproc opencv_imgcodecs yaml-cpp)
