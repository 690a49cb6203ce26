openapi: 3.1.0
info:
  title: ASR robot protocol
  version: 1.0.0
  summary: What a robot-side bridge serves so that the ASR server can drive the robot
  description: |
    The ASR server's `http` adapter calls these endpoints on the robot's side: a bridge that
    moves the base and the pan-tilt unit and runs the object detectors. `asr-server sim-robot`
    serves the simulated MILD this way, and `clients/ros1/asr_ros/` (robot_bridge) maps it onto ROS 1.

    Conventions:
    - Every pose is in the world (map) frame: `{"position":[x,y,z],"orientation":[w,x,y,z]}`.
      **Quaternions are [w, x, y, z]**, as everywhere in the ASR API. ROS writes them
      x, y, z, w (`geometry_msgs/Quaternion`): a bridge must reorder them.
    - Lengths in metres, angles in radians (field names end in `_m`, `_rad`, `_s` where it
      helps). A configuration is the base pose (x, y, theta) and the PTU angles (pan, tilt).
    - Errors are RFC 9457 `application/problem+json` documents. An unreachable goal is a 422
      problem of type `urn:asr:robot:unreachable` that also says where the robot is; a failed
      detector is a 503 of type `urn:asr:robot:detector-failure`.
    - `POST /move` and `POST /detect` carry an `Idempotency-Key` header: a request repeated with
      the same key (the server retries when an answer was lost) must get the first answer
      again and must not move or detect twice.
    - A move that takes long may answer 202 with an operation and a `Location` to poll.
  license:
    name: BSD-3-Clause
    url: https://opensource.org/licenses/BSD-3-Clause
servers:
  - url: http://127.0.0.1:8090
    description: '`asr-server sim-robot` (its default port)'
security: []
paths:
  /capabilities:
    get:
      operationId: getCapabilities
      summary: What the robot is (kinematics, camera frustum, speeds, detectable types)
      description: Sessions plan with these numbers instead of MILD's defaults.
      responses:
        '200':
          description: the robot's capabilities
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Capabilities'
  /state:
    get:
      operationId: getState
      summary: Where the robot is now
      responses:
        '200':
          description: the configuration and the camera poses it gives
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/State'
  /move:
    post:
      operationId: move
      summary: Move base and PTU to a configuration
      description: >-
        A goal whose base pose is where the base stands moves only the PTU: after a base stopped
        off its goal the server turns the head alone to look where the planned view looked.
      parameters:
        - $ref: '#/components/parameters/IdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/MoveRequest'
      responses:
        '200':
          description: the goal was reached
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/MoveResult'
        '202':
          description: the move goes on; poll the operation at Location
          headers:
            Location:
              description: path of the operation, e.g. /operations/op-7
              schema: {type: string}
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Operation'
        '400':
          $ref: '#/components/responses/ProtocolProblem'
        '422':
          description: the goal is unreachable (type urn:asr:robot:unreachable), or the request is invalid
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/UnreachableProblem'
        '503':
          $ref: '#/components/responses/ProtocolProblem'
  /operations/{id}:
    parameters:
      - name: id
        in: path
        required: true
        schema: {type: string}
    get:
      operationId: getOperation
      summary: A move that answered 202
      responses:
        '200':
          description: running, succeeded (with the move result) or failed (with a problem)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Operation'
        '404':
          $ref: '#/components/responses/ProtocolProblem'
  /detect:
    post:
      operationId: detect
      summary: Run the detectors of some object types at the current configuration
      parameters:
        - $ref: '#/components/parameters/IdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/DetectRequest'
      responses:
        '200':
          description: the objects seen, in the world frame
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DetectionResult'
        '400':
          $ref: '#/components/responses/ProtocolProblem'
        '422':
          $ref: '#/components/responses/ProtocolProblem'
        '503':
          $ref: '#/components/responses/ProtocolProblem'
  /stop:
    post:
      operationId: stop
      summary: Stop moving now
      responses:
        '200':
          description: stopped
          content:
            application/json:
              schema:
                type: object
                required: [stopped, configuration]
                additionalProperties: false
                properties:
                  stopped: {type: boolean}
                  configuration:
                    $ref: '#/components/schemas/Configuration'
  /reset:
    post:
      operationId: reset
      summary: 'The simulator only (asr-server sim-robot): back to a start, seeded afresh'
      description: |
        Not part of what a robot serves: `asr-server sim-robot` has it so that a reused
        simulator repeats a run. The robot stands at `start` (its `--start` if absent) with
        its randomness seeded with `seed` (its `--seed` if absent), as when the process began;
        stored Idempotency-Key answers are forgotten. A start off the map or in an obstacle is
        a 422 at `/start`.
      requestBody:
        required: false
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              properties:
                start:
                  $ref: '#/components/schemas/Configuration'
                seed: {type: integer, minimum: 0, maximum: 9007199254740992}
      responses:
        '200':
          description: reset
          content:
            application/json:
              schema:
                type: object
                required: [reset, seed, configuration]
                additionalProperties: false
                properties:
                  reset: {type: boolean}
                  seed: {type: integer, minimum: 0}
                  configuration:
                    $ref: '#/components/schemas/Configuration'
        '400':
          $ref: '#/components/responses/ProtocolProblem'
        '422':
          $ref: '#/components/responses/ProtocolProblem'
components:
  parameters:
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      required: false
      description: the same key, the same answer; the robot acts once
      schema: {type: string, maxLength: 200}
  responses:
    ProtocolProblem:
      description: an error
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProtocolProblem'
  schemas:
    Configuration:
      type: object
      required: [x, y, theta]
      additionalProperties: false
      properties:
        x: {type: number, description: 'base x, metres'}
        y: {type: number, description: 'base y, metres'}
        theta: {type: number, description: 'base yaw, radians'}
        pan: {type: number, default: 0, description: 'radians, positive turns the head counter-clockwise'}
        tilt: {type: number, default: 0, description: 'radians, positive looks up'}
    ProtocolPose:
      type: object
      required: [position, orientation]
      additionalProperties: false
      properties:
        position:
          type: array
          items: {type: number}
          minItems: 3
          maxItems: 3
        orientation:
          type: array
          description: unit quaternion [w, x, y, z] (not ROS's x, y, z, w)
          items: {type: number}
          minItems: 4
          maxItems: 4
    ProtocolProblem:
      type: object
      required: [type, title, status, detail]
      properties:
        type: {type: string}
        title: {type: string}
        status: {type: integer}
        detail: {type: string}
        pointer: {type: string}
        instance: {type: string}
    Capabilities:
      type: object
      required: [protocol_version]
      additionalProperties: false
      properties:
        protocol_version:
          type: integer
          const: 1
        name: {type: string}
        robot:
          type: object
          description: the kinematic chain (defaults are MILD's)
          additionalProperties: false
          properties:
            pan_min_rad: {type: number}
            pan_max_rad: {type: number}
            tilt_min_rad: {type: number}
            tilt_max_rad: {type: number}
            head_height_m: {type: number, description: 'height of the tilt axis and the camera'}
            stereo_baseline_m: {type: number}
            camera_forward_m: {type: number, description: 'camera offset from the tilt axis, forward'}
            camera_up_m: {type: number, description: 'camera offset from the tilt axis, up'}
            pan_axis_offset_m:
              type: array
              description: the pan axis in the base frame [x, y]
              items: {type: number}
              minItems: 2
              maxItems: 2
            view_distance_m: {type: number, description: 'distance to the view centre'}
        frustum:
          type: object
          required: [fovx_rad, fovy_rad, ncp_m, fcp_m]
          additionalProperties: false
          properties:
            fovx_rad: {type: number}
            fovy_rad: {type: number}
            ncp_m: {type: number, description: 'near clipping plane'}
            fcp_m: {type: number, description: 'far clipping plane'}
        speeds:
          type: object
          additionalProperties: false
          properties:
            base_m_s: {type: number}
            base_rad_s: {type: number}
            ptu_rad_s: {type: number}
        detectable_types:
          type: array
          description: the object types the detectors know (empty = any)
          items: {type: string}
        exact_detector:
          type: boolean
          default: false
          description: |
            the detections are the truth (a simulator without sensing errors): a session whose
            request leaves `confirmations` out then confirms no found object; any real detector
            leaves this false.
    State:
      type: object
      required: [configuration]
      additionalProperties: false
      properties:
        configuration:
          $ref: '#/components/schemas/Configuration'
        view:
          $ref: '#/components/schemas/ProtocolPose'
        left_camera:
          $ref: '#/components/schemas/ProtocolPose'
        right_camera:
          $ref: '#/components/schemas/ProtocolPose'
        timestamp: {type: string, description: 'ISO 8601, UTC'}
    MoveRequest:
      type: object
      required: [goal]
      additionalProperties: false
      properties:
        goal:
          $ref: '#/components/schemas/Configuration'
    MoveResult:
      type: object
      required: [reached, configuration, seconds]
      additionalProperties: false
      properties:
        reached: {type: boolean}
        configuration:
          $ref: '#/components/schemas/Configuration'
        seconds: {type: number, minimum: 0, description: 'how long the move took'}
        error: {type: string, description: 'why the goal was not reached'}
    UnreachableProblem:
      type: object
      required: [type, title, status, detail]
      properties:
        type: {type: string}
        title: {type: string}
        status: {type: integer}
        detail: {type: string}
        pointer: {type: string}
        instance: {type: string}
        reached: {type: boolean, const: false}
        configuration:
          $ref: '#/components/schemas/Configuration'
        seconds: {type: number, minimum: 0}
        error: {type: string}
    Operation:
      type: object
      required: [id, status]
      additionalProperties: false
      properties:
        id: {type: string}
        status:
          type: string
          enum: [running, succeeded, failed]
        result:
          $ref: '#/components/schemas/MoveResult'
        problem:
          $ref: '#/components/schemas/UnreachableProblem'
    DetectRequest:
      type: object
      required: [types]
      additionalProperties: false
      properties:
        types:
          type: array
          items: {type: string}
          maxItems: 1000
    DetectionResult:
      type: object
      required: [objects, seconds]
      additionalProperties: false
      properties:
        objects:
          type: array
          maxItems: 10000
          items:
            type: object
            required: [type, pose]
            additionalProperties: false
            properties:
              type: {type: string}
              id: {type: string, description: 'instance id'}
              pose:
                $ref: '#/components/schemas/ProtocolPose'
              confidence: {type: number, minimum: 0, maximum: 1, default: 1}
        seconds: {type: number, minimum: 0, description: 'how long detection took'}
