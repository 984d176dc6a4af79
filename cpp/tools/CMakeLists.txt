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
