# Tests on data msvio did not make: the real EuRoC V1_01 IMU and trajectory (first 60 s) with
# images rendered by ../shared/tools/render_hybrid.py (scripts/render_hybrid.sh). The render is a
# ctest fixture (8-10 min on 2 cores, once: a complete render in the build folder is reused).
set(MSVIO_HYBRID_DIR ${PROJECT_BINARY_DIR}/hybrid/euroc_v101_first60s)
add_test(NAME hybrid.render COMMAND ${PROJECT_SOURCE_DIR}/scripts/render_hybrid.sh ${MSVIO_HYBRID_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(hybrid.render PROPERTIES FIXTURES_SETUP hybrid_data TIMEOUT 3600 LABELS hybrid)

add_executable(hybrid_test_real_imu test_real_imu.cpp)
target_link_libraries(hybrid_test_real_imu PRIVATE msvio::eval msvio::io nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_include_directories(hybrid_test_real_imu PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(hybrid_test_real_imu PRIVATE MSVIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MSVIO_BINARY_DIR="${PROJECT_BINARY_DIR}" MSVIO_HYBRID_DIR="${MSVIO_HYBRID_DIR}")
msvio_target_flags(hybrid_test_real_imu)
add_dependencies(hybrid_test_real_imu msvio_cli)
gtest_discover_tests(hybrid_test_real_imu WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  PROPERTIES TIMEOUT ${MSVIO_TEST_TIMEOUT} LABELS hybrid FIXTURES_REQUIRED hybrid_data DISCOVERY_TIMEOUT 60)
