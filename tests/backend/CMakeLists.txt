msvio_add_module_tests(MODULE backend DEPS msvio::eval msvio::io msvio::sim)
