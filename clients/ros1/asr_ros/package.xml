<?xml version="1.0"?>
<package format="2">
  <name>asr_ros</name>
  <version>0.1.0</version>
  <description>
    The ROS 1 side of the ASR server: a robot bridge that serves the server's robot protocol
    (move_base, a JointState PTU, tf and a typed detector interface), the SearchScenes action
    backed by an ASR session, rviz markers of a session and bags of its events.
  </description>
  <maintainer email="asr-server@example.org">ASR server developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>actionlib_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>move_base_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosbag</exec_depend>
</package>
