# Helpers shared by every module, test and benchmark target.

# Warnings and sanitizers for project code only (dependencies are SYSTEM includes).
function(msvio_target_flags target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(MSVIO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(MSVIO_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
  if(MSVIO_SANITIZE_THREAD)
    target_compile_options(${target} PRIVATE -fsanitize=thread -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=thread)
  endif()
endfunction()

# msvio_add_module(NAME <m> SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
# Creates static library msvio_<m> (alias msvio::<m>), exported and installed.
function(msvio_add_module)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(target msvio_${ARG_NAME})
  if(NOT ARG_SOURCES)
    return()  # a module folder that has no sources yet
  endif()
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(msvio::${ARG_NAME} ALIAS ${target})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${ARG_NAME})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  msvio_target_flags(${target})
  if(MSVIO_SANITIZE)
    target_link_options(${target} INTERFACE -fsanitize=address,undefined)
  endif()
  if(MSVIO_SANITIZE_THREAD)
    target_link_options(${target} INTERFACE -fsanitize=thread)
  endif()
  install(TARGETS ${target} EXPORT msvioTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  set_property(GLOBAL APPEND PROPERTY MSVIO_MODULE_TARGETS ${target})
endfunction()

# msvio_add_test(NAME <test_x> SOURCES ... DEPS ...)
# Tests run from the source root so that ../shared/data paths resolve as documented.
function(msvio_add_test)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(${ARG_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${ARG_NAME} PRIVATE
    MSVIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MSVIO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  msvio_target_flags(${ARG_NAME})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT ${MSVIO_TEST_TIMEOUT})
  endif()
  gtest_discover_tests(${ARG_NAME} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

# msvio_add_bench(NAME <bench_x> SOURCES ... DEPS ...)
function(msvio_add_bench)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} benchmark::benchmark benchmark::benchmark_main)
  target_include_directories(${ARG_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # shared synthetic problems
  msvio_target_flags(${ARG_NAME})
endfunction()

# msvio_add_module_tests(MODULE <m> [DEPS ...]): one test executable per tests/<m>/test_*.cpp,
# named after the file, linked against msvio::<m> (and DEPS). A new test file needs no CMake edit.
function(msvio_add_module_tests)
  cmake_parse_arguments(ARG "" "MODULE;TIMEOUT" "DEPS" ${ARGN})
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
  if(NOT TARGET msvio_${ARG_MODULE})
    return()
  endif()
  foreach(src IN LISTS test_sources)
    get_filename_component(name ${src} NAME_WE)
    msvio_add_test(NAME ${ARG_MODULE}_${name} SOURCES ${src} DEPS msvio::${ARG_MODULE} ${ARG_DEPS}
      TIMEOUT ${ARG_TIMEOUT} LABELS ${ARG_MODULE})
  endforeach()
endfunction()
