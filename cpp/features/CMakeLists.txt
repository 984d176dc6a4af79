# sng_features: the model inputs built once (SNG path, TBT ids, command, ego, image), for the
# runtime, training and evaluation. No torch: Eigen, OpenCV, the SNG core. See README.md.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(sng_features STATIC
  counterfactual.cc
  plan_smoothing.cc
  feature_builder.cc
  feature_config.cc
  image_preprocess.cc
  light_features.cc
  token_encoder.cc)
target_include_directories(sng_features PUBLIC ${CMAKE_SOURCE_DIR}/cpp)
target_include_directories(sng_features SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(sng_features PUBLIC sng_core sng_json sng_vehicle PRIVATE ${OpenCV_LIBS})
sng_target_warnings(sng_features)

sng_python_module(NAME _features SOURCES features_py.cc LIBS sng_features)

sng_cc_test(NAME features_test
  SOURCES test/counterfactual_test.cc test/feature_builder_test.cc test/feature_config_test.cc test/image_preprocess_test.cc
          test/light_features_test.cc test/plan_smoothing_test.cc test/token_encoder_test.cc
  LIBS sng_features sng_lcmtypes ${OpenCV_LIBS})
