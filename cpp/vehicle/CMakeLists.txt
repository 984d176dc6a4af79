# sng_vehicle: the ego vehicle's size and limits (header only), read by the PDM scorer, the
# runtime and, through sng._vehicle, by the Python world, scorer and model export.
add_library(sng_vehicle INTERFACE)
target_include_directories(sng_vehicle INTERFACE ${PROJECT_SOURCE_DIR}/cpp)

sng_python_module(NAME _vehicle SOURCES vehicle_py.cc LIBS sng_vehicle)

sng_cc_test(NAME vehicle_test SOURCES test/vehicle_test.cc LIBS sng_vehicle)
