msvio_add_module_tests(MODULE pipeline DEPS msvio::io msvio::eval msvio::sim)

# The demo's embedded scenario (apps/msvio) and the msvio binary the demo test runs.
if(TARGET pipeline_test_demo)
  target_link_libraries(pipeline_test_demo PRIVATE msvio_demo_scenario nlohmann_json::nlohmann_json)
  add_dependencies(pipeline_test_demo msvio_cli)
endif()

# The command-line bad-input and crash-safety suites run the msvio binary (cli_test_util.h).
foreach(t pipeline_test_cli_bad_input pipeline_test_cli_interrupt pipeline_test_realistic_flight
    pipeline_test_rest_static)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE nlohmann_json::nlohmann_json)
    add_dependencies(${t} msvio_cli)
  endif()
endforeach()
