# Installs the project into a scratch prefix and builds a tiny consumer against it with
# find_package(msvio): proves that the installed headers, libraries and package config work.
add_test(NAME install.find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBINARY_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${PROJECT_BINARY_DIR}/install_test
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_install_test.cmake)
set_tests_properties(install.find_package_consumer PROPERTIES TIMEOUT 600 LABELS install)
