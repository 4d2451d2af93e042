msvio_add_module_tests(MODULE pipeline DEPS msvio::io msvio::eval msvio::sim)
