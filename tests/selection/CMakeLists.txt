msvio_add_module_tests(MODULE selection DEPS msvio::io)
