cmake_minimum_required(VERSION 3.21)
project(place_by_touch_interfaces)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(rcl_interfaces REQUIRED)
find_package(action_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "action/PlaceByTouch.action"
  DEPENDENCIES geometry_msgs rcl_interfaces action_msgs
)

# The ROS wheels of the package index export the include paths of the machine they were built on
# (e.g. /opt/python/cp311-cp311/include/python3.11); CMake refuses imported targets whose include
# directories do not exist. Drop those (generator expressions are kept): the headers they stood for
# reach our targets through Python3::Module and the packages' own include directories.
get_property(_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_t IN LISTS _imported)
  get_target_property(_dirs ${_t} INTERFACE_INCLUDE_DIRECTORIES)
  if(_dirs)
    set(_kept "")
    foreach(_d IN LISTS _dirs)
      if(_d MATCHES "^\\$<" OR EXISTS "${_d}")
        list(APPEND _kept "${_d}")
      endif()
    endforeach()
    set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
  endif()
endforeach()

ament_package()
