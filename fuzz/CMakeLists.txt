# libFuzzer targets for the dataset readers (fuzz/README.md; run them with scripts/fuzz.sh).
# Built only with -DMSVIO_BUILD_FUZZ=ON and clang: the top-level CMakeLists.txt then compiles
# every project library with -fsanitize=fuzzer-no-link,address,undefined, and these link the
# libFuzzer driver.
find_package(ZLIB REQUIRED)
foreach(target fuzz_euroc_csv fuzz_sensor_yaml fuzz_config_yaml fuzz_png fuzz_tum)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE msvio::io ${ZLIB_LIBRARIES} opencv_imgcodecs)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
# Seed corpus writer for fuzz_png (a plain program).
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE opencv_core opencv_imgcodecs)
