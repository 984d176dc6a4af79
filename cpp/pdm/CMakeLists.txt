# sng_pdm: the PDM score's hot loops in C++: plan tracking (kinematic bicycle + LQR tracker),
# the reference planner's IDM rollout and the metrics' polyline projection. Used by
# python/sng/eval (simulation.py, reference.py, geometry.py) through the pybind11 module sng._pdm.
add_library(sng_pdm collision_metrics.cc idm.cc polyline.cc tracker.cc)
target_include_directories(sng_pdm PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
target_link_libraries(sng_pdm PUBLIC Eigen3::Eigen sng_collision sng_vehicle)
sng_target_warnings(sng_pdm)

sng_python_module(NAME _pdm SOURCES pdm_py.cc LIBS sng_pdm)

sng_cc_test(NAME tracker_test SOURCES test/tracker_test.cc LIBS sng_pdm)
sng_cc_test(NAME idm_test SOURCES test/idm_test.cc LIBS sng_pdm)
sng_cc_test(NAME collision_metrics_test SOURCES test/collision_metrics_test.cc LIBS sng_pdm)
sng_cc_test(NAME polyline_test SOURCES test/polyline_test.cc LIBS sng_pdm)
sng_cc_benchmark(NAME pdm_benchmark SOURCES pdm_benchmark.cc LIBS sng_pdm)
