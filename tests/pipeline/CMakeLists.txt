msvio_add_module_tests(MODULE pipeline DEPS msvio::io msvio::eval msvio::sim)

# The demo's embedded scenario (apps/msvio) and the msvio binary the demo test runs.
if(TARGET pipeline_test_demo)
  target_link_libraries(pipeline_test_demo PRIVATE msvio_demo_scenario nlohmann_json::nlohmann_json)
  add_dependencies(pipeline_test_demo msvio_cli)
endif()

# Tests that load configuration files as `msvio` does use its AppConfig (apps/msvio/app_config.h).
foreach(t pipeline_test_failure_recovery pipeline_test_pipelined)
  if(TARGET ${t})
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/apps/msvio)
  endif()
endforeach()
