# The planner runtime: sng_planner and its libraries. See README.md in this folder.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Torch REQUIRED)

# Typed JSON access (metadata.json, token_table.json) on nlohmann-json (Debian
# nlohmann-json3-dev); the feature library uses it too.
find_package(nlohmann_json 3.10 REQUIRED)
add_library(sng_json STATIC json.cc)
target_include_directories(sng_json PUBLIC ${CMAKE_SOURCE_DIR}/cpp)
target_link_libraries(sng_json PRIVATE nlohmann_json::nlohmann_json)
sng_target_warnings(sng_json)

# Pure helpers with no collision or torch inside; the image preprocessing and the token encoder
# come from the feature library (cpp/features), the runtime's names for them from the forwarding
# headers image_preprocess.h and token_encoder.h here.
add_library(sng_runtime_base STATIC
  fallback.cc
  model_metadata.cc
  planner_params.cc)
target_include_directories(sng_runtime_base PUBLIC ${CMAKE_SOURCE_DIR}/cpp)
target_link_libraries(sng_runtime_base PUBLIC sng_features sng_json sng_vehicle)
sng_target_warnings(sng_runtime_base)

# The model behind runtime/model.h: the only target that sees torch headers.
add_library(sng_runtime_torch STATIC torch_model.cc)
target_link_libraries(sng_runtime_torch PUBLIC sng_runtime_base PRIVATE ${TORCH_LIBRARIES})
sng_target_warnings(sng_runtime_torch)

sng_cc_test(NAME runtime_base_test
  SOURCES test/json_test.cc test/planner_params_test.cc test/fallback_test.cc
          test/model_metadata_test.cc
  LIBS sng_runtime_base)

if(NOT (TARGET sng_core AND TARGET sng_collision))
  message(STATUS "runtime: sng_core or sng_collision not in this tree yet; sng_planner skipped")
  return()
endif()

# guard.cc links sng_pdm (the IDM, the polyline projection); cpp/pdm is added after this folder,
# CMake resolves the name when it generates.
add_library(sng_runtime STATIC
  collision_check.cc
  converters.cc
  explainer.cc
  finite_output.cc
  guard.cc
  planner.cc
  planner_node.cc
  ring_prediction.cc
  synthetic_scene.cc
  wire_check.cc)
target_include_directories(sng_runtime SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(sng_runtime
  PUBLIC sng_runtime_base sng_core sng_lcmtypes
  PRIVATE sng_collision sng_pdm ${OpenCV_LIBS})
sng_target_warnings(sng_runtime)

sng_python_module(NAME _runtime SOURCES runtime_py.cc LIBS sng_runtime)

add_executable(sng_planner sng_planner_main.cc)
target_link_libraries(sng_planner PRIVATE sng_runtime sng_runtime_torch)
sng_target_warnings(sng_planner)

sng_cc_test(NAME runtime_test
  SOURCES test/converters_test.cc test/planner_test.cc test/wire_check_test.cc
          test/finite_output_test.cc test/planner_node_test.cc test/guard_test.cc
          test/collision_check_test.cc test/explainer_test.cc test/guard_lights_test.cc
          test/guard_pass_test.cc test/ring_prediction_test.cc
  LIBS sng_runtime)
