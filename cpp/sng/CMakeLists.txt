# sng_core: the SNG algorithms (route, localisation, navigation path, noise, TBT, command).
# Pure: Eigen only, no I/O, no LCM, no torch.
add_library(sng_core
  check.cc
  command.cc
  localization.cc
  maneuver.cc
  navigation_path.cc
  path_noise.cc
  pose2.cc
  route.cc
  segment_grid.cc
  sng.cc
  sng_params.cc
  tbt.cc)
target_include_directories(sng_core PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
target_link_libraries(sng_core PUBLIC Eigen3::Eigen Threads::Threads)
sng_target_warnings(sng_core)

sng_python_module(NAME _sng_core SOURCES sng_py.cc LIBS sng_core)

sng_cc_test(NAME route_test SOURCES test/route_test.cc LIBS sng_core)
sng_cc_test(NAME segment_grid_test SOURCES test/segment_grid_test.cc LIBS sng_core)
sng_cc_test(NAME localization_test SOURCES test/localization_test.cc LIBS sng_core)
sng_cc_test(NAME navigation_path_test SOURCES test/navigation_path_test.cc LIBS sng_core)
sng_cc_test(NAME tbt_test SOURCES test/tbt_test.cc LIBS sng_core)
sng_cc_test(NAME command_test SOURCES test/command_test.cc LIBS sng_core)
sng_cc_test(NAME sng_test SOURCES test/sng_test.cc LIBS sng_core)

sng_cc_benchmark(NAME sng_core_benchmark SOURCES sng_core_benchmark.cc LIBS sng_core)
