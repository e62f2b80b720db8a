<?xml version="1.0"?>
<package format="3">
  <name>tessera</name>
  <version>0.1.0</version>
  <description>
    Tessera: a surgical-simulation toolkit (soft tissue, tool interaction, distension fluid,
    endoscope rendering and video tool tracking) with ROS 1 interfaces. The numerical core builds
    and tests without ROS.
  </description>
  <maintainer email="tessera@example.org">Tessera developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>rosbag</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>cv_bridge</depend>
  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
</package>
