# One object a detector found, as the robot protocol's DetectedObject: its type, the id of its
# instance, its pose (in the frame of the message that holds it) and a confidence in [0, 1].
string type
string instance_id
geometry_msgs/Pose pose
float64 confidence
