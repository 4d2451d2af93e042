# Google Benchmark suites, one file per module: bench_<module>.cpp.
foreach(module IN LISTS MSVIO_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_${module}.cpp)
    msvio_add_bench(NAME bench_${module} SOURCES bench_${module}.cpp DEPS msvio::msvio)
  endif()
endforeach()
