# The planner runtime: sng_planner and its libraries. See README.md in this folder.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Torch REQUIRED)

# Pure helpers with no SNG core, collision or torch inside.
add_library(sng_runtime_base STATIC
  fallback.cc
  image_preprocess.cc
  json.cc
  model_metadata.cc
  planner_params.cc
  token_encoder.cc)
target_include_directories(sng_runtime_base PUBLIC ${CMAKE_SOURCE_DIR}/cpp)
target_include_directories(sng_runtime_base SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(sng_runtime_base PRIVATE ${OpenCV_LIBS})
sng_target_warnings(sng_runtime_base)

# The model behind runtime/model.h: the only target that sees torch headers.
add_library(sng_runtime_torch STATIC torch_model.cc)
target_link_libraries(sng_runtime_torch PUBLIC sng_runtime_base PRIVATE ${TORCH_LIBRARIES})
sng_target_warnings(sng_runtime_torch)

sng_python_module(NAME _runtime SOURCES runtime_py.cc LIBS sng_runtime_base)

sng_cc_test(NAME runtime_base_test
  SOURCES test/json_test.cc test/token_encoder_test.cc test/image_preprocess_test.cc
          test/planner_params_test.cc test/fallback_test.cc
  LIBS sng_runtime_base ${OpenCV_LIBS})

if(NOT (TARGET sng_core AND TARGET sng_collision))
  message(STATUS "runtime: sng_core or sng_collision not in this tree yet; sng_planner skipped")
  return()
endif()

add_library(sng_runtime STATIC
  collision_check.cc
  converters.cc
  finite_output.cc
  planner.cc
  planner_node.cc
  synthetic_scene.cc
  wire_check.cc)
target_include_directories(sng_runtime SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(sng_runtime
  PUBLIC sng_runtime_base sng_core sng_lcmtypes
  PRIVATE sng_collision ${OpenCV_LIBS})
sng_target_warnings(sng_runtime)

add_executable(sng_planner sng_planner_main.cc)
target_link_libraries(sng_planner PRIVATE sng_runtime sng_runtime_torch)
sng_target_warnings(sng_planner)

sng_cc_test(NAME runtime_test
  SOURCES test/converters_test.cc test/planner_test.cc test/wire_check_test.cc
          test/finite_output_test.cc test/planner_node_test.cc
  LIBS sng_runtime)
