msvio_add_module_tests(MODULE io)

# The application config (include/msvio/pipeline/app_config.h) aggregates every module's options,
# so its test links the umbrella.
if(TARGET msvio_io)
  msvio_add_test(NAME io_test_app_config SOURCES app_config_test.cpp DEPS msvio::msvio LABELS io)
endif()
