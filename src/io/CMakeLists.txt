file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# zlib: the 8-bit grey PNG fast path (png_gray8.cpp) inflates with it directly. libpng (which
# OpenCV decodes PNGs with): image_file.cpp asks it why a PNG is rejected, for the warning.
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
msvio_add_module(NAME io SOURCES ${sources}
  DEPS msvio::core msvio::sensors opencv_core opencv_imgcodecs yaml-cpp PRIVATE_DEPS ${ZLIB_LIBRARIES} ${PNG_LIBRARIES})
