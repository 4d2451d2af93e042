msvio_add_module_tests(MODULE aux DEPS msvio::sim)
