# The detector's answer to DetectionRequest request_id: the objects found, their poses in
# header.frame_id (the bridge transforms them into the map frame).
std_msgs/Header header
uint32 request_id
DetectedObject[] objects
