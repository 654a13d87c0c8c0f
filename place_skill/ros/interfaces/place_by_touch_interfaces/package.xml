<?xml version="1.0"?>
<package format="3">
  <name>place_by_touch_interfaces</name>
  <version>0.1.0</version>
  <description>The PlaceByTouch action of place-by-touch.</description>
  <maintainer email="maintainers@users.noreply.example">place-by-touch maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <depend>rcl_interfaces</depend>
  <depend>action_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
