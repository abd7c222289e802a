cmake_minimum_required(VERSION 3.8)
project(imap_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
set(deps builtin_interfaces std_msgs geometry_msgs sensor_msgs shape_msgs trajectory_msgs)
foreach(dep ${deps})
  find_package(${dep} REQUIRED)
endforeach()

# Every .msg/.srv/.action in the package: a new file needs no edit here.
file(GLOB interface_files RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
  msg/*.msg srv/*.srv action/*.action)
list(SORT interface_files)

rosidl_generate_interfaces(${PROJECT_NAME} ${interface_files} DEPENDENCIES ${deps})
ament_export_dependencies(rosidl_default_runtime)
ament_package()
