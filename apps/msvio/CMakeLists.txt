# The msvio command-line tool. Each subcommand lives in its own cmd_<name>.cpp and registers
# itself through commands.h; the CLI uses only the library's public API.
file(GLOB MSVIO_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)

# `msvio demo` embeds its default scenario, so it runs from any directory and when installed:
# the header is regenerated whenever the scenario file changes (it is a configure dependency).
set(MSVIO_DEMO_SCENARIO_NAME scenarios/euroc_room.yaml)
set(MSVIO_DEMO_SCENARIO_FILE ${PROJECT_SOURCE_DIR}/${MSVIO_DEMO_SCENARIO_NAME})
file(READ ${MSVIO_DEMO_SCENARIO_FILE} MSVIO_DEMO_SCENARIO_TEXT)
if(MSVIO_DEMO_SCENARIO_TEXT MATCHES "\\)msvio_yaml_")
  message(FATAL_ERROR "${MSVIO_DEMO_SCENARIO_FILE} contains the raw-string delimiter")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${MSVIO_DEMO_SCENARIO_FILE})
configure_file(demo_scenario_text.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/demo_scenario_text.h @ONLY)
add_library(msvio_demo_scenario STATIC demo_scenario.cpp)
target_include_directories(msvio_demo_scenario
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(msvio_demo_scenario PUBLIC msvio::msvio)
msvio_target_flags(msvio_demo_scenario)

add_executable(msvio_cli main.cpp interrupt.cpp ${MSVIO_CMD_SOURCES})
set_target_properties(msvio_cli PROPERTIES OUTPUT_NAME msvio)
target_link_libraries(msvio_cli PRIVATE msvio::msvio msvio_demo_scenario CLI11::CLI11)
msvio_target_flags(msvio_cli)
install(TARGETS msvio_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
