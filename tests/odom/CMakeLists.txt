msvio_add_module_tests(MODULE odom DEPS msvio::sim)
