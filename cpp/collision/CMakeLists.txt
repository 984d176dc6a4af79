# sng_collision: oriented-box collision and drivable-area checks (FCL narrow phase). Used by the
# evaluation (PDM score NC/TTC/DAC, closed-loop infractions) and by the runtime's safety check.
find_package(fcl REQUIRED)

add_library(sng_collision collision.cc drivable_area.cc)
target_include_directories(sng_collision PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
target_link_libraries(sng_collision PUBLIC Eigen3::Eigen PRIVATE fcl)
sng_target_warnings(sng_collision)

sng_python_module(NAME _collision SOURCES collision_py.cc LIBS sng_collision)

sng_cc_test(NAME collision_test SOURCES test/collision_test.cc LIBS sng_collision)
sng_cc_test(NAME drivable_area_test SOURCES test/drivable_area_test.cc LIBS sng_collision)
sng_cc_benchmark(NAME collision_benchmark SOURCES collision_benchmark.cc LIBS sng_collision)
