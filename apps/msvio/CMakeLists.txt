# The msvio command-line tool. Each subcommand lives in its own cmd_<name>.cpp and registers
# itself through commands.h; the CLI uses only the library's public API.
file(GLOB MSVIO_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(msvio_cli main.cpp ${MSVIO_CMD_SOURCES})
set_target_properties(msvio_cli PROPERTIES OUTPUT_NAME msvio)
target_link_libraries(msvio_cli PRIVATE msvio::msvio CLI11::CLI11)
msvio_target_flags(msvio_cli)
install(TARGETS msvio_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
