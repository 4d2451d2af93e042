file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
msvio_add_module(NAME eval SOURCES ${sources} DEPS msvio::core msvio::io PRIVATE_DEPS nlohmann_json::nlohmann_json)
