# Project-wide compile flags for targets we own (generated and third-party code excluded).
function(sng_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
  if(SNG_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# sng_cc_test(NAME name SOURCES a.cc ... LIBS lib ...): one gtest executable registered with ctest.
function(sng_cc_test)
  if(NOT SNG_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  set_target_properties(${T_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  sng_target_warnings(${T_NAME})
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 60)
endfunction()

# sng_cc_benchmark(NAME name SOURCES a.cc ... LIBS lib ...): a Google Benchmark program in bin/.
function(sng_cc_benchmark)
  if(NOT SNG_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(B "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${B_NAME} ${B_SOURCES})
  target_link_libraries(${B_NAME} PRIVATE ${B_LIBS} benchmark::benchmark)
  sng_target_warnings(${B_NAME})
endfunction()

# sng_python_module(NAME _name SOURCES a.cc ... LIBS lib ...): a pybind11 module importable as
# sng._name once python/sng/__init__.py has added the build folder to the package path.
function(sng_python_module)
  cmake_parse_arguments(M "" "NAME" "SOURCES;LIBS" ${ARGN})
  pybind11_add_module(${M_NAME} ${M_SOURCES})
  target_link_libraries(${M_NAME} PRIVATE ${M_LIBS})
  set_target_properties(${M_NAME} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${SNG_PYTHON_OUT})
  sng_target_warnings(${M_NAME})
endfunction()
