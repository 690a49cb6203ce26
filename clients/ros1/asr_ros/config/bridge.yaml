# robot_bridge: where the robot protocol is served and the ROS names it maps onto. Loaded into
# the node's private namespace by the launch files (<rosparam file=... />); every key is
# optional, the values here are the defaults.
listen: {host: 127.0.0.1, port: 8091}
frames:
  map: map              # the world frame of the ASR server (poses are answered in it)
  base: base_link       # tf map -> base gives x, y and theta
  cameras: []           # tf frames of the left and right cameras, sent with each detection request
move_base:
  action: move_base     # move_base_msgs/MoveBaseAction
  timeout_s: 120
ptu:
  command_topic: /ptu/command   # sensor_msgs/JointState: name [pan, tilt], position [rad, rad]
  state_topic: /ptu/state       # sensor_msgs/JointState
  pan_joint: ptu_pan
  tilt_joint: ptu_tilt
  tolerance_rad: 0.005
  timeout_s: 15
detection:
  request_topic: /asr/detect/request  # asr_ros/DetectionRequest
  result_topic: /asr/detect/result    # asr_ros/DetectionResult, answering its request_id
  timeout_s: 30
# capabilities: what GET /capabilities answers (the robot protocol's Capabilities); MILD's
# numbers by default. Override the fields of your robot, e.g.
# capabilities:
#   name: my-robot
#   robot: {tilt_min_rad: -0.7, head_height_m: 1.35}
#   frustum: {fovx_rad: 0.6, fovy_rad: 0.45, ncp_m: 0.3, fcp_m: 2.0}
