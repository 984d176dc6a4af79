# LCM code generation at build time (nothing generated is committed).
#
# sng_lcm_types(TARGET t JAR_NAME j SOURCES dir) makes:
#   - INTERFACE library `t` with the C++ headers (<package>/<type>.hpp) on its include path;
#   - Python modules in ${SNG_PYTHON_OUT} (the sng package's build folder);
#   - ${CMAKE_BINARY_DIR}/java/<j>.jar, for lcm-spy (CLASSPATH=<jar> lcm-spy).
find_program(LCM_GEN_EXECUTABLE lcm-gen REQUIRED)
find_package(Java 11 COMPONENTS Development)

function(sng_lcm_types)
  cmake_parse_arguments(L "" "TARGET;JAR_NAME;SOURCES" "" ${ARGN})
  file(GLOB lcm_files CONFIGURE_DEPENDS ${L_SOURCES}/*.lcm)
  set(gen_root ${CMAKE_BINARY_DIR}/lcmgen)
  set(cpp_out ${gen_root}/cpp)
  set(java_out ${gen_root}/java)
  set(py_out ${gen_root}/python)

  set(cpp_headers "")
  set(java_sources "")
  set(py_sources "")
  foreach(f ${lcm_files})
    get_filename_component(type ${f} NAME_WE)
    list(APPEND cpp_headers ${cpp_out}/sng/${type}.hpp)
    list(APPEND java_sources ${java_out}/sng/${type}.java)
    list(APPEND py_sources ${SNG_PYTHON_OUT}/${type}.py)
  endforeach()

  # One command generates all three languages; the Python files are copied next to the
  # extension modules (the generated package __init__.py is not: python/sng owns it).
  add_custom_command(
    OUTPUT ${cpp_headers} ${java_sources} ${py_sources}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${gen_root}
    COMMAND ${LCM_GEN_EXECUTABLE} -x --cpp-hpath ${cpp_out} -j --jpath ${java_out}
            -p --ppath ${py_out} ${lcm_files}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${SNG_PYTHON_OUT}
    COMMAND ${CMAKE_COMMAND} -DSRC=${py_out}/sng -DDST=${SNG_PYTHON_OUT}
            -P ${CMAKE_SOURCE_DIR}/cmake/CopyLcmPython.cmake
    DEPENDS ${lcm_files} ${CMAKE_SOURCE_DIR}/cmake/CopyLcmPython.cmake
    COMMENT "lcm-gen: C++, Java and Python for ${L_SOURCES}"
    VERBATIM)
  add_custom_target(${L_TARGET}_gen ALL DEPENDS ${cpp_headers} ${py_sources})

  add_library(${L_TARGET} INTERFACE)
  add_dependencies(${L_TARGET} ${L_TARGET}_gen)
  # SYSTEM: generated code is not held to the project's warning flags.
  target_include_directories(${L_TARGET} SYSTEM INTERFACE ${cpp_out})
  target_link_libraries(${L_TARGET} INTERFACE lcm)

  if(Java_FOUND)
    include(UseJava)
    get_filename_component(lcm_prefix ${LCM_GEN_EXECUTABLE} DIRECTORY)
    find_file(LCM_JAR lcm.jar
      HINTS ${lcm_DIR}/../../../share/java ${lcm_prefix}/../share/java
            ${Python_SITEARCH}/share/java
      REQUIRED)
    set(jar ${CMAKE_BINARY_DIR}/java/${L_JAR_NAME}.jar)
    add_custom_command(
      OUTPUT ${jar}
      COMMAND ${CMAKE_COMMAND} -E rm -rf ${gen_root}/java_classes
      COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_root}/java_classes ${CMAKE_BINARY_DIR}/java
      COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${LCM_JAR} -d ${gen_root}/java_classes ${java_sources}
      COMMAND ${Java_JAR_EXECUTABLE} cf ${jar} -C ${gen_root}/java_classes .
      DEPENDS ${java_sources}
      COMMENT "javac + jar: ${jar}"
      VERBATIM)
    add_custom_target(${L_TARGET}_jar ALL DEPENDS ${jar})
    set(SNG_LCM_JAR ${LCM_JAR} CACHE INTERNAL "lcm.jar used for the types jar")
  else()
    message(WARNING "No Java compiler: the lcm-spy types jar is not built")
  endif()
endfunction()
