# Each folder is one library (or tool) with its tests in test/ beside it. The glob is re-checked
# at every build, so a new folder with a CMakeLists.txt joins the build without a manual re-run.
add_subdirectory(tools)
file(GLOB sng_cpp_dirs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
# Dependency order: the vehicle, core, collision, feature and PDM libraries before the runtime
# that links them.
set(sng_cpp_order vehicle sng collision features pdm runtime)
foreach(dir ${sng_cpp_order})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
foreach(f ${sng_cpp_dirs})
  get_filename_component(d ${f} DIRECTORY)
  get_filename_component(dir ${d} NAME)
  if(NOT dir STREQUAL "tools" AND NOT dir IN_LIST sng_cpp_order)
    add_subdirectory(${dir})
  endif()
endforeach()
