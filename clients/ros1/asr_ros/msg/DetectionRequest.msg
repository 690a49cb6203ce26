# A request to the detector: look for these object types now, from where the cameras stand.
# request_id numbers the requests; the answer (DetectionResult) repeats it.
uint32 request_id
string[] types
# The left and right camera poses of the view, in header.frame_id (the map frame), camera
# looking along its z axis; empty when the bridge cannot compute them.
std_msgs/Header header
geometry_msgs/Pose[] camera_views
