# One event of an ASR session, as the server's API gives it (GET /v1/sessions/{id}/events):
# its id, kind (transition, robot, detection, recognition, prediction, view, outcome), the
# states it leads from and to, its message, and its details as the API's JSON object.
std_msgs/Header header
string session_id
uint64 id
string kind
string from_state
string to_state
string message
string details_json
