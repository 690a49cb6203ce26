"""asr_ros: the ROS 1 side of the ASR server (bridge, SearchScenes action, markers, bags)."""
