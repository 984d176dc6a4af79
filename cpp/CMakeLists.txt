# Each folder is one library (or tool) with its tests in test/ beside it.
add_subdirectory(tools)
foreach(dir sng collision runtime)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
