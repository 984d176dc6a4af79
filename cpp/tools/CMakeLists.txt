# lcm_echo: receives every project LCM type on <prefix>IN_<type>, decodes it, re-encodes the
# decoded struct and publishes it on <prefix>OUT_<type>. Used by tests/test_lcm_contract.py to
# prove the message contract across processes and languages.
add_executable(lcm_echo lcm_echo.cc)
target_link_libraries(lcm_echo PRIVATE sng_lcmtypes)
sng_target_warnings(lcm_echo)

# SpyCheck.jar: lcm-spy's type lookup and decode, headless (tests/test_lcm_contract.py).
if(Java_FOUND AND SNG_LCM_JAR)
  set(spycheck_jar ${CMAKE_BINARY_DIR}/java/spycheck.jar)
  set(spycheck_classes ${CMAKE_BINARY_DIR}/java/spycheck_classes)
  add_custom_command(
    OUTPUT ${spycheck_jar}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${spycheck_classes}
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${SNG_LCM_JAR} -d ${spycheck_classes}
            ${CMAKE_CURRENT_SOURCE_DIR}/java/SpyCheck.java
    COMMAND ${Java_JAR_EXECUTABLE} cf ${spycheck_jar} -C ${spycheck_classes} .
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/java/SpyCheck.java
    COMMENT "javac + jar: ${spycheck_jar}"
    VERBATIM)
  add_custom_target(spycheck_jar ALL DEPENDS ${spycheck_jar})
endif()

# sng_spy_plugin.jar: the lcm-spy plugin that draws trajectory_t, sng_t and route_t in a 2-D view
# (java/SngPlanPlugin.java; scripts/lcm-spy puts it on the CLASSPATH), and SpyPluginCheck in the
# same jar: the plugin found, handed messages and painted the way lcm-spy does, without a screen
# (tests/test_lcm_spy_plugin.py).
if(Java_FOUND AND SNG_LCM_JAR)
  set(types_jar ${CMAKE_BINARY_DIR}/java/sng_lcmtypes.jar)
  set(plugin_jar ${CMAKE_BINARY_DIR}/java/sng_spy_plugin.jar)
  set(plugin_classes ${CMAKE_BINARY_DIR}/java/spy_plugin_classes)
  set(plugin_sources ${CMAKE_CURRENT_SOURCE_DIR}/java/SngPlanPlugin.java
                     ${CMAKE_CURRENT_SOURCE_DIR}/java/SpyPluginCheck.java)
  add_custom_command(
    OUTPUT ${plugin_jar}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${plugin_classes}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${plugin_classes}
    COMMAND ${Java_JAVAC_EXECUTABLE} -Xlint:all -Werror -cp ${SNG_LCM_JAR}:${types_jar}
            -d ${plugin_classes} ${plugin_sources}
    COMMAND ${Java_JAR_EXECUTABLE} cf ${plugin_jar} -C ${plugin_classes} .
    DEPENDS ${plugin_sources} ${types_jar} sng_lcmtypes_jar
    COMMENT "javac + jar: ${plugin_jar}"
    VERBATIM)
  add_custom_target(spy_plugin_jar ALL DEPENDS ${plugin_jar})
endif()
