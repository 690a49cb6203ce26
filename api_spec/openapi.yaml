openapi: 3.1.0
info:
  title: ASR server
  version: 0.1.0
  summary: Active Scene Recognition over HTTP/JSON
  description: |
    Stores scene categories, their demonstrations and learned ISM-tree models, object type
    metadata and environments, and imports the asr-ros formats.

    Conventions used by every endpoint:
    - A pose is `{"position":[x,y,z],"orientation":[w,x,y,z]}` in the world frame (metres).
      Quaternions are normalized on input; a zero or non-finite quaternion is a 422. Output
      quaternions have w ≥ 0.
    - Angles are radians unless the field name ends in `_deg`.
    - Field names are snake_case. Unknown fields in a request body are a 422, so that typos
      do not pass silently.
    - Errors are RFC 9457 `application/problem+json` documents; `pointer` is the JSON
      pointer of the bad field in the request body (or the name of the bad query or path
      parameter).
    - Every write is one transaction: a request that fails stores nothing.
  contact:
    name: the ASR server developers
  license:
    name: BSD-3-Clause
    url: https://opensource.org/licenses/BSD-3-Clause
servers:
  - url: http://127.0.0.1:8080
    description: local server (`make run`)
tags:
  - name: system
    description: health, readiness, metrics and this document
  - name: object-types
    description: object type metadata (lines of sight, bounding box, detection time)
  - name: scene-categories
    description: scene categories and their demonstrations
  - name: models
    description: learned or imported ISM trees of the categories
  - name: recognition
    description: passive scene recognition
  - name: prediction
    description: object pose prediction and scene-model sampling
  - name: next-best-view
    description: next-best-view estimation and line-of-sight invalidation
  - name: sessions
    description: ASR sessions driving a robot through the search
  - name: jobs
    description: background work (learning a model by relation-topology optimisation)
  - name: environments
    description: rooms (occupancy grid, furniture, simulated object placements)
  - name: imports
    description: import of asr-ros files
  - name: viewer
    description: the web viewer's page and files (clients/web)
# Authentication is optional: a server without tokens needs none (docs/API.md).
security:
  - {}
  - bearerAuth: []
paths:
  /ui:
    get:
      tags: [viewer]
      operationId: getViewer
      summary: The web viewer
      description: |
        The viewer's page (also at `/ui/`): sessions live (server-sent events) or replayed,
        top-down and 3D views, scenes and the state machine, and a playground for recognize /
        predict / next-best-view (docs/VIEWER.md). Served from the build's `bin/web` folder (or
        `--web-root`); nothing is loaded from another origin. 404 when the server has no
        viewer files.
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '200':
          description: the page
          content:
            text/html:
              schema:
                type: string
        '404':
          $ref: '#/components/responses/NotFound'
  /ui/{file}:
    parameters:
      - name: file
        in: path
        required: true
        description: a file of the viewer (scripts, styles, vendor/three.module.js)
        schema:
          type: string
    get:
      tags: [viewer]
      operationId: getViewerFile
      summary: A file of the web viewer
      description: 'Only the files found in the web folder at start are served (no other path).'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '200':
          description: the file
          content:
            text/javascript:
              schema:
                type: string
            text/css:
              schema:
                type: string
        '404':
          $ref: '#/components/responses/NotFound'
  /livez:
    get:
      tags: [system]
      operationId: getLivez
      summary: Liveness
      description: 200 while the process serves HTTP.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '200':
          description: alive
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Status'
              example: {status: ok}
        '503':
          $ref: '#/components/responses/Unavailable'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
  /v1/robot-protocol.yaml:
    get:
      tags: [system]
      operationId: getRobotProtocol
      summary: The robot protocol that robot bridges serve (referenced by this document)
      description: 'The robot protocol that robot-side bridges serve for the `http` adapter (docs/ROBOTS.md).'
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: the OpenAPI document of the robot protocol
          content:
            application/yaml:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
  /readyz:
    get:
      tags: [system]
      operationId: getReadyz
      summary: Readiness
      description: 200 when the database answers; 503 while the server drains on shutdown.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '200':
          description: ready
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Status'
              example: {status: ready}
        '503':
          $ref: '#/components/responses/Unavailable'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
  /metrics:
    get:
      tags: [system]
      operationId: getMetrics
      summary: Prometheus metrics
      description: |
        Prometheus text format: `asr_http_requests_total{route,method,status}` and the
        histogram `asr_http_request_duration_seconds{route,method}`. `route` is the path
        template (`/v1/scene-categories/{name}`), or `unmatched`.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: metrics
          content:
            text/plain:
              schema:
                type: string
        '503':
          $ref: '#/components/responses/Unavailable'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
  /v1/openapi.yaml:
    get:
      tags: [system]
      operationId: getOpenApi
      summary: This document
      description: 'The OpenAPI document this server was built with.'
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: the OpenAPI document the server implements
          content:
            application/yaml:
              schema:
                type: string
        '503':
          $ref: '#/components/responses/Unavailable'

        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
  /v1/object-types:
    get:
      tags: [object-types]
      operationId: listObjectTypes
      summary: List object types
      description: 'Every object type with its effective metadata (defaults filled in), a page at a time.'
      parameters:
        - $ref: '#/components/parameters/Limit'
        - $ref: '#/components/parameters/After'
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: all object types, by name
          content:
            application/json:
              schema:
                type: object
                required: [object_types, next]
                additionalProperties: false
                properties:
                  next:
                    type: [string, 'null']
                    description: the next page (limit and after cursor), null on the last
                  object_types:
                    type: array
                    items:
                      $ref: '#/components/schemas/ObjectType'
        '503':
          $ref: '#/components/responses/Unavailable'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
  /v1/object-types/{type}:
    parameters:
      - $ref: '#/components/parameters/TypeName'
    get:
      tags: [object-types]
      operationId: getObjectType
      summary: Get an object type
      description: Effective values; `*_default` says where a default was applied.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: the object type
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ObjectType'
        '404':
          $ref: '#/components/responses/NotFound'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
    put:
      tags: [object-types]
      operationId: putObjectType
      summary: Create or replace an object type
      description: |
        A full replacement: omitted fields (and fields given as null) take their defaults — nine
        lines of sight around (0,0,−1), a cube of half extent 0.05 m, 3.0 s detection time, no
        mesh, not rotation invariant — even if the type had other values before (e.g. imported
        ones). To change one field and keep the others, use PATCH.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ObjectTypePut'
            example:
              lines_of_sight: [[0, 0, -1], [0, 0.5, -0.866]]
              detection_seconds: 3.0
      parameters:
        - $ref: '#/components/parameters/IfMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: replaced
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ObjectType'
        '201':
          description: created
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ObjectType'
        '400':
          $ref: '#/components/responses/BadRequest'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '412':
          $ref: '#/components/responses/PreconditionFailed'
    patch:
      tags: [object-types]
      operationId: patchObjectType
      summary: Change some fields of an object type
      description: |
        A JSON merge patch (RFC 7396): the fields the body names replace the stored ones, a field
        given as null goes back to its default, every other field is kept. The type must exist.
      requestBody:
        required: true
        content:
          application/merge-patch+json:
            schema:
              $ref: '#/components/schemas/ObjectTypePut'
            example:
              detection_seconds: 2.0
          application/json:
            schema:
              $ref: '#/components/schemas/ObjectTypePut'
            example:
              detection_seconds: 2.0
      parameters:
        - $ref: '#/components/parameters/IfMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: the object type after the change
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ObjectType'
        '400':
          $ref: '#/components/responses/BadRequest'
        '404':
          $ref: '#/components/responses/NotFound'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '412':
          $ref: '#/components/responses/PreconditionFailed'
    delete:
      tags: [object-types]
      operationId: deleteObjectType
      summary: Delete an object type
      description: 'Deletes the type''s metadata; sessions and planning then use the defaults.'
      parameters:
        - $ref: '#/components/parameters/IfMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '204':
          description: deleted
        '404':
          $ref: '#/components/responses/NotFound'

        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '412':
          $ref: '#/components/responses/PreconditionFailed'
  /v1/scene-categories:
    get:
      tags: [scene-categories]
      operationId: listSceneCategories
      summary: List scene categories
      description: 'Every scene category with its counts (demonstrations, snapshots) and whether it has a model, a page at a time.'
      parameters:
        - $ref: '#/components/parameters/Limit'
        - $ref: '#/components/parameters/After'
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: all categories, by name
          content:
            application/json:
              schema:
                type: object
                required: [scene_categories, next]
                additionalProperties: false
                properties:
                  next:
                    type: [string, 'null']
                    description: the next page (limit and after cursor), null on the last
                  scene_categories:
                    type: array
                    items:
                      $ref: '#/components/schemas/SceneCategory'
        '503':
          $ref: '#/components/responses/Unavailable'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
    post:
      tags: [scene-categories]
      operationId: createSceneCategory
      summary: Create a scene category
      description: 'Creates an empty category; demonstrations and a model follow. 409 if the name exists; the same request again under its Idempotency-Key gets the first answer.'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SceneCategoryCreate'
            example: {name: breakfast, description: a breakfast table}
      parameters:
        - $ref: '#/components/parameters/IdempotencyKey'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '201':
          description: created
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SceneCategory'
        '400':
          $ref: '#/components/responses/BadRequest'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'
        '406':
          $ref: '#/components/responses/NotAcceptable'
  /v1/scene-categories/{name}:
    parameters:
      - $ref: '#/components/parameters/CategoryName'
    get:
      tags: [scene-categories]
      operationId: getSceneCategory
      summary: Get a scene category
      description: 'The category''s summary.'
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: the category
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SceneCategory'
        '404':
          $ref: '#/components/responses/NotFound'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
    delete:
      tags: [scene-categories]
      operationId: deleteSceneCategory
      summary: Delete a scene category with its demonstrations and model
      description: 'Deletes the category with its demonstrations and model (one transaction).'
      parameters:
        - $ref: '#/components/parameters/IfMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '204':
          description: deleted
        '404':
          $ref: '#/components/responses/NotFound'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '412':
          $ref: '#/components/responses/PreconditionFailed'
  /v1/scene-categories/{name}/demonstrations:
    parameters:
      - $ref: '#/components/parameters/CategoryName'
    get:
      tags: [scene-categories]
      operationId: listDemonstrations
      summary: List the demonstrations of a category
      description: 'The category''s demonstrations (ids and counts), a page at a time.'
      parameters:
        - $ref: '#/components/parameters/Limit'
        - $ref: '#/components/parameters/After'
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: demonstrations in the order they were added
          content:
            application/json:
              schema:
                type: object
                required: [demonstrations, next]
                additionalProperties: false
                properties:
                  next:
                    type: [string, 'null']
                    description: the next page (limit and after cursor), null on the last
                  demonstrations:
                    type: array
                    items:
                      $ref: '#/components/schemas/DemonstrationSummary'
        '404':
          $ref: '#/components/responses/NotFound'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
    post:
      tags: [scene-categories]
      operationId: addDemonstration
      summary: Add a demonstration (ordered snapshots)
      description: |
        At most one observation per (type, id) in a snapshot; at most 100,000 snapshots,
        1,000 objects per snapshot and 200,000 observations per request (422 naming
        `/snapshots` beyond); 64 MiB body. Each observation is checked as soon as it is read,
        so the first bad one ends the request (its pointer in the problem) without the rest of
        the body being decoded. Under an Idempotency-Key, the same request again gets the first
        answer and adds nothing.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/DemonstrationCreate'
            example:
              snapshots:
                - objects:
                    - type: Cup
                      id: '1'
                      pose: {position: [0.5, 0.1, 0.75], orientation: [1, 0, 0, 0]}
                    - type: PlateDeep
                      id: '1'
                      pose: {position: [0.6, 0.0, 0.74], orientation: [1, 0, 0, 0]}
      parameters:
        - $ref: '#/components/parameters/IdempotencyKey'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '201':
          description: stored
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DemonstrationSummary'
        '400':
          $ref: '#/components/responses/BadRequest'
        '404':
          $ref: '#/components/responses/NotFound'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'
        '406':
          $ref: '#/components/responses/NotAcceptable'
  /v1/scene-categories/{name}/demonstrations/{id}:
    parameters:
      - $ref: '#/components/parameters/CategoryName'
      - name: id
        in: path
        required: true
        description: demonstration id
        schema:
          type: integer
          minimum: 1
    get:
      tags: [scene-categories]
      operationId: getDemonstration
      summary: Get a demonstration with its snapshots
      description: 'One demonstration with all of its snapshots.'
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: the demonstration
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Demonstration'
        '404':
          $ref: '#/components/responses/NotFound'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
    delete:
      tags: [scene-categories]
      operationId: deleteDemonstration
      summary: Delete a demonstration
      description: 'Deletes one demonstration; the model stays until it is learned again.'
      parameters:
        - $ref: '#/components/parameters/IfMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '204':
          description: deleted
        '404':
          $ref: '#/components/responses/NotFound'

        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '412':
          $ref: '#/components/responses/PreconditionFailed'
  /v1/scene-categories/{name}/model:
    parameters:
      - $ref: '#/components/parameters/CategoryName'
    post:
      tags: [models]
      operationId: learnModel
      summary: Learn the category's ISM tree from its stored demonstrations
      description: |
        `trainer: heuristic` (the default) runs the heuristic trainer (ALGORITHMS.md §2.4) over
        all snapshots of all demonstrations of the category, in order, and stores the tree in
        one transaction (201), replacing any model (imported or learned) the category had.
        `trainer: combinatorial` queues a job (202, `Location: /v1/jobs/{id}`) that searches
        for the relation topology of least cost (ALGORITHMS.md §2.5: false positives,
        recognition work and prediction error) and stores its tree when it succeeds; bad
        parameters are refused now (422 naming the field), not in the job. The body is
        optional; omitted parameters take their defaults.
      requestBody:
        required: false
        content:
          application/json:
            schema:
              anyOf:  # told apart by trainer (heuristic when absent)
                - $ref: '#/components/schemas/TrainerParameters'
                - $ref: '#/components/schemas/CombinatorialParameters'
            example: {use_clustering: true, max_angle_deviation_deg: 45}
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '503':
          $ref: '#/components/responses/Unavailable'
        '201':
          description: learned and stored (the heuristic trainer)
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ModelSummary'
        '202':
          description: queued as a job (the combinatorial trainer); follow Location
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '400':
          $ref: '#/components/responses/BadRequest'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'
        '406':
          $ref: '#/components/responses/NotAcceptable'
    get:
      tags: [models]
      operationId: getModel
      summary: Summary of the category's ISM tree
      description: 'The ISM tree: its ISMs, their votes and how they refer to each other.'
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: the model
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ModelSummary'
        '404':
          $ref: '#/components/responses/NotFound'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
    delete:
      tags: [models]
      operationId: deleteModel
      summary: Delete the category's model (its demonstrations stay)
      description: 'Deletes the learned or imported ISM tree; the demonstrations stay.'
      parameters:
        - $ref: '#/components/parameters/IfMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '204':
          description: deleted
        '404':
          $ref: '#/components/responses/NotFound'

        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '412':
          $ref: '#/components/responses/PreconditionFailed'
  /v1/jobs:
    get:
      tags: [jobs]
      operationId: listJobs
      summary: Jobs, newest first
      description: |
        Every job the server keeps (the newest 1000 ended ones and all queued or running), newest
        first, at most `limit`.
      parameters:
        - name: limit
          in: query
          required: false
          schema:
            type: integer
            minimum: 1
            maximum: 1000
            default: 100
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '200':
          description: the jobs
          content:
            application/json:
              schema:
                type: object
                required: [jobs]
                additionalProperties: false
                properties:
                  jobs:
                    type: array
                    items:
                      $ref: '#/components/schemas/Job'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '422':
          $ref: '#/components/responses/Invalid'
        '304':
          $ref: '#/components/responses/NotModified'
  /v1/jobs/{id}:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [jobs]
      operationId: getJob
      summary: A job's state, progress and (once it succeeded) result
      description: |
        `state` is queued, running, succeeded, failed or cancelled. While it runs, `progress`
        tells the phase, the topologies evaluated, the best cost so far and the time elapsed; a
        job that a server stop cut short says `interrupted` and runs again (or, after a start
        with --no-resume, has failed). Servers sharing a database show every job; one whose
        server stopped is taken over by another (docs/FLEET.md).
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '200':
          description: the job
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
    delete:
      tags: [jobs]
      operationId: deleteJob
      summary: Forget an ended job (its model stays)
      description: |
        409 while the job is queued or running (cancel it first), on any server of a fleet
        (the detail names the server running it).
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '204':
          description: deleted
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
  /v1/jobs/{id}/cancel:
    parameters:
      - $ref: '#/components/parameters/JobId'
    post:
      tags: [jobs]
      operationId: cancelJob
      summary: Ask a job to end
      description: |
        A queued job ends `cancelled` at once; a running one at its next check (within a
        second), storing nothing — the answer may still say `running`. 409 once it has ended.
        Sent to a server that shares the database with the one running the job, the cancel
        reaches that server through the database (within a second).
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '200':
          description: the job as it is now
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
  /v1/jobs/{id}/events:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [jobs]
      operationId: jobEvents
      summary: A job's changes as server-sent events
      description: |
        With `Accept: text/event-stream`: `event: job` with the job (data: the Job) at once and
        after every change (progress at most every 200 ms, a new phase at once), a `: heartbeat`
        comment after 15 s of quiet, and `event: end` (data `{"state": …}`) once the job has
        ended; then the response ends. Counts against the event-stream limit (503 beyond).
        With `Accept: application/json`: the job, as GET /v1/jobs/{id}.
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '200':
          description: the job's changes
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
            text/event-stream:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/recognize:
    post:
      tags: [recognition]
      operationId: recognize
      summary: Passive scene recognition
      description: |
        Recognizes scene instances among the given objects with the ISM trees of the
        categories (ALGORITHMS.md §3). Every instance is returned (acceptance threshold 0 by
        default), sorted by confidence. Models imported from asr-ros are evaluated as the
        original library does (orientation test on the rotated x axes); learned models as
        ALGORITHMS.md specifies (docs/ALGORITHMS.md). 4 MiB body; at most 10,000 objects.
        A category of `categories` the database lacks is a 422 at its pointer whose detail
        names the closest categories (names are case-sensitive).
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/RecognizeRequest'
            example:
              objects:
                - type: Cup
                  id: '016025054100'
                  pose: {position: [0.69, -0.03, -0.60], orientation: [-0.718, 0.695, 0.017, 0.018]}
              rater: simple
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '503':
          $ref: '#/components/responses/Unavailable'
        '200':
          description: the instances found (possibly none)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RecognizeResponse'
        '400':
          $ref: '#/components/responses/BadRequest'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'

        '406':
          $ref: '#/components/responses/NotAcceptable'
  /v1/predict:
    post:
      tags: [prediction]
      operationId: predict
      summary: Predict the poses of missing objects (one sampling round)
      description: |
        Takes either `objects` (recognized first, with the recognition parameters of
        /v1/recognize) or `instances` (as /v1/recognize returns them). The partial instances
        (those with missing objects) form the buffer; the m best per category are preselected,
        `sample_size` of them are drawn with replacement in proportion to their confidence, and
        the missing objects of every draw are predicted along the shortest ISM path
        (ALGORITHMS.md §4–5): ⌈L_S/k_S⌉ predictions per draw and missing object by default
        (L_S the demonstration length, k_S the draws of the category). The answer lists the
        drawn instances and those that remain; sessions keep that buffer between rounds.
        Same inputs and seed, same predictions.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/PredictRequest'
            example:
              objects:
                - type: Cup
                  id: '016025054100'
                  pose: {position: [0.69, -0.03, -0.60], orientation: [-0.718, 0.695, 0.017, 0.018]}
              categories: [scene_a]
              sample_size: 20
              seed: 1
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '503':
          $ref: '#/components/responses/Unavailable'
        '200':
          description: the predictions of this round (possibly none)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PredictResponse'
        '400':
          $ref: '#/components/responses/BadRequest'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'

        '406':
          $ref: '#/components/responses/NotAcceptable'
  /v1/next-best-view:
    post:
      tags: [next-best-view]
      operationId: nextBestView
      summary: The next best view onto a cloud of predicted object poses
      description: |
        Rates candidate views (hexagonal grid of camera positions × spiral orientations within
        the tilt limits, refined iteratively around the best) by the utility of the predictions
        they see against the inverse costs of reaching them (ALGORITHMS.md §6), and chooses
        the object types to search there exactly. `used_views` count against the cloud
        first; objects with ≥ 80 % of their lines deactivated drop out. With `environment`,
        its occupancy grid (inflated for the robot) prunes camera and base positions. No view
        with utility above the minimum is `found: false` with a `reason`, not an error. An
        `environment` the database lacks is a 422 at `/environment` naming the closest ones.
        Angles in `robot` are radians; parameters ending in `_deg` are degrees.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/NbvRequest'
            example:
              predictions:
                - type: Cup
                  id: ''
                  pose: {position: [2.0, 0.0, 0.75], orientation: [1, 0, 0, 0]}
                  lines_of_sight: [{direction: [-1, 0, 0.3], active: true}]
              robot: {x: 0, y: 0, theta: 0, pan: 0, tilt: 0}
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '503':
          $ref: '#/components/responses/Unavailable'
        '200':
          description: the best view, or found false with the reason
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/NbvResponse'
        '400':
          $ref: '#/components/responses/BadRequest'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'
        '406':
          $ref: '#/components/responses/NotAcceptable'
  /v1/next-best-view/invalidate:
    post:
      tags: [next-best-view]
      operationId: invalidateLinesOfSight
      summary: Deactivate the lines of sight a failed detection ruled out
      description: |
        For the predictions of `object_types` inside the frustum of the reached `view` (or of
        the view of `configuration`), deactivates every active line of sight pointing towards
        the camera within the update angle (45° by default; ALGORITHMS.md §6.10). Returns the
        predictions with their updated flags and the number deactivated.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/InvalidateRequest'
            example:
              predictions: [{type: Cup, pose: {position: [2.0, 0.0, 0.75], orientation: [1, 0, 0, 0]},
                             lines_of_sight: [{direction: [-1, 0, 0.3], active: true}]}]
              configuration: {x: 0.9, y: 0.0, theta: 0.0, pan: 0.0, tilt: -0.3}
              object_types: [Cup]
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '503':
          $ref: '#/components/responses/Unavailable'
        '200':
          description: the updated predictions
          content:
            application/json:
              schema:
                type: object
                required: [deactivated, predictions]
                additionalProperties: false
                properties:
                  deactivated:
                    type: integer
                    minimum: 0
                  predictions:
                    type: array
                    items:
                      $ref: '#/components/schemas/NbvPrediction'
        '400':
          $ref: '#/components/responses/BadRequest'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'

        '406':
          $ref: '#/components/responses/NotAcceptable'
  /v1/sessions:
    get:
      tags: [sessions]
      operationId: listSessions
      summary: List ASR sessions
      description: 'Every session (id, environment, state, outcome, steps, times), newest first unless `order=oldest`, a page at a time (each page''s `next` link keeps the order).'
      parameters:
        - $ref: '#/components/parameters/Limit'
        - $ref: '#/components/parameters/After'
        - name: order
          in: query
          description: '`newest` (the default: the most recently created first) or `oldest`; ties of creation time go by id'
          schema: {type: string, enum: [newest, oldest], default: newest}
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: all sessions in the order asked for (newest first by default)
          content:
            application/json:
              schema:
                type: object
                required: [sessions, next]
                additionalProperties: false
                properties:
                  next:
                    type: [string, 'null']
                    description: the next page (limit and after cursor), null on the last
                  sessions:
                    type: array
                    items:
                      $ref: '#/components/schemas/SessionListItem'
        '503':
          $ref: '#/components/responses/Unavailable'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
    post:
      tags: [sessions]
      operationId: createSession
      summary: Create an ASR session
      description: |
        A session searches the environment for the objects of its categories with a robot
        adapter: the simulated MILD (`sim`), a robot over the robot protocol (`http`), or a
        robot the client drives (`external`) (ALGORITHMS.md §10–11, docs/ROBOTS.md). It starts
        idle: `step` advances it one transition, `run` drives it to an outcome in the
        background. Every step is written to the database; after a restart a session continues
        where it was: a `sim` session is rebuilt by replaying its steps with the same seed, any
        other from the recorded answers of its robot, which is then asked where it is.
        An `environment`, a category of `categories` or of `required_scenes` that the
        database (or the session) lacks is a 422 at its pointer whose detail names the closest
        names (names are case-sensitive); nothing is stored.
        When the robot fails (no answer, an error), the session ends `aborted` with reason
        `robot_unavailable: …` or `robot_error: …` naming the call, `resumable: true`; `run`
        (or `step`) tries the failed call again.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SessionRequest'
            example:
              environment: story_1
              categories: [Gedeck_Ende, gedeck, Gedeck_Schrank_2, Spuelkorb_3]
              robot: {adapter: sim, start: {x: -1.1, y: -0.34, theta: 1.92, pan: 0, tilt: -0.61}}
              required_scenes: [{categories: [Gedeck_Ende, gedeck, Gedeck_Schrank_2, Spuelkorb_3], min_confidence: 0.85}]
              limits: {max_views: 200}
              seed: 1
      parameters:
        - $ref: '#/components/parameters/IdempotencyKey'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '201':
          description: created
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Session'
        '400':
          $ref: '#/components/responses/BadRequest'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'
        '502':
          $ref: '#/components/responses/RobotUnavailable'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '409':
          $ref: '#/components/responses/Conflict'
  /v1/sessions/{id}:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    get:
      tags: [sessions]
      operationId: getSession
      summary: State, found objects, scenes, views and statistics of a session
      description: 'The session: state, outcome, found and missing objects, required scenes, instances, views, statistics and the pending robot command. While a step runs, the state after the last step.'
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: the session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Session'
        '404':
          $ref: '#/components/responses/NotFound'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
    delete:
      tags: [sessions]
      operationId: deleteSession
      summary: Stop and delete a session with its events
      description: 'Stops the session between steps and deletes it with its events and robot answers. Servers sharing one database: a session another server is running is not deleted (409); cancel it first.'
      parameters:
        - $ref: '#/components/parameters/IfMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '409':
          $ref: '#/components/responses/Conflict'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '204':
          description: deleted
        '404':
          $ref: '#/components/responses/NotFound'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '412':
          $ref: '#/components/responses/PreconditionFailed'
  /v1/sessions/{id}/step:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    post:
      tags: [sessions]
      operationId: stepSession
      summary: One transition of the state machine
      description: 'One transition of the state machine; answers when it is done (or when it waits for a command of a client-driven robot). A suspended session is resumed.'
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: the session after the step
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Session'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
  /v1/sessions/{id}/run:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    post:
      tags: [sessions]
      operationId: runSession
      summary: Run the session to its outcome in the background
      description: 'Runs the session to its outcome on the session executor; a suspended session (robot failure) is resumed. Follow it with GET or the events. Servers sharing one database: any of them takes the request; a session another server is running already answers as it stands (running), and a run whose server stopped is taken over by another one within a lease (--session-lease-seconds).'
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '202':
          description: running; follow it with GET or the events
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Session'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
  /v1/sessions/{id}/cancel:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    post:
      tags: [sessions]
      operationId: cancelSession
      summary: Stop a session (outcome aborted, reason cancelled)
      description: 'Stops the robot and ends the session as aborted (reason cancelled). Servers sharing one database: a session another server is running is cancelled by that server when it next looks for cancels (within a second); the answer shows it as it stands until then.'
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: the cancelled session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Session'
        '404':
          $ref: '#/components/responses/NotFound'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
  /v1/sessions/{id}/robot-results:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    post:
      tags: [sessions]
      operationId: postRobotResult
      summary: The result of the pending robot command (adapter external)
      description: |
        Answers the command the session shows as `pending` (its `id` is the `command_id`):
        `{"state": …}` for kind state, `{"move": …}` for move, `{"detect": …}` for detect, in the
        robot protocol's JSON, or `{"failure": {"kind", "message"}}` if the robot could not do
        it (the session then suspends as for any robot failure). The same command answered
        again is accepted once (`duplicate: true`, nothing changes); another command id is a 409.
        Servers sharing a database all show the pending command and take its result: one that
        does not run the session relays it to the one that does and answers as that server
        does (docs/FLEET.md).
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/RobotResult'
            example:
              command_id: c41327-3
              result: {move: {reached: true, configuration: {x: -0.9, y: -0.1, theta: 1.9, pan: 0.1, tilt: -0.5}, seconds: 4.2}}
      parameters:
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: accepted
          content:
            application/json:
              schema:
                type: object
                required: [command_id, accepted, duplicate]
                additionalProperties: false
                properties:
                  command_id: {type: string}
                  accepted: {type: boolean}
                  duplicate: {type: boolean}
        '400':
          $ref: '#/components/responses/BadRequest'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'
        '406':
          $ref: '#/components/responses/NotAcceptable'
  /v1/sessions/{id}/events:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    get:
      tags: [sessions]
      operationId: sessionEvents
      summary: The session's events (every transition, view, detection, recognition, outcome)
      description: |
        With `Accept: text/event-stream`: one held-open response (chunked) of server-sent
        events after `Last-Event-ID` (or `after`), each with its `id:` and `event:` (the kind);
        first what is stored, then each event as the session persists it, a `: heartbeat`
        comment after 15 s of quiet, and finally `event: end` (data `{"finished": true,
        "last_event_id": N}`) once the session will add no more (finished, suspended or
        deleted); then the response ends. With `limit` the response ends after that many
        events instead (no `end`; reconnect with `Last-Event-ID`). An EventSource that loses the
        connection reconnects with `Last-Event-ID` and gets exactly the events it missed. A
        client that does not read for 30 s is dropped; at most 1000 streams are open at once
        (503 beyond). Otherwise a JSON page of the events after `after`, which never waits.
      parameters:
        - name: after
          in: query
          required: false
          description: return events with a larger id
          schema:
            type: integer
            minimum: 0
            default: 0
        - name: limit
          in: query
          required: false
          schema:
            type: integer
            minimum: 1
            maximum: 10000
            default: 1000
        - name: Last-Event-ID
          in: header
          required: false
          description: the last event the client has (event streams)
          schema:
            type: string
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: events in order
          content:
            application/json:
              schema:
                type: object
                required: [events, next_after, finished]
                additionalProperties: false
                properties:
                  events:
                    type: array
                    items:
                      $ref: '#/components/schemas/SessionEvent'
                  next_after:
                    type: integer
                  finished:
                    type: boolean
            text/event-stream:
              schema:
                type: string
        '404':
          $ref: '#/components/responses/NotFound'
        '422':
          $ref: '#/components/responses/Invalid'
        '503':
          $ref: '#/components/responses/Unavailable'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
  /v1/environments:
    get:
      tags: [environments]
      operationId: listEnvironments
      summary: List environments
      description: 'Every environment (name, object and furniture counts, whether it has an occupancy map), a page at a time.'
      parameters:
        - $ref: '#/components/parameters/Limit'
        - $ref: '#/components/parameters/After'
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: all environments, by name
          content:
            application/json:
              schema:
                type: object
                required: [environments, next]
                additionalProperties: false
                properties:
                  next:
                    type: [string, 'null']
                    description: the next page (limit and after cursor), null on the last
                  environments:
                    type: array
                    items:
                      $ref: '#/components/schemas/EnvironmentSummary'
        '503':
          $ref: '#/components/responses/Unavailable'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
  /v1/environments/{name}:
    parameters:
      - name: name
        in: path
        required: true
        description: environment name
        schema:
          type: string
    get:
      tags: [environments]
      operationId: getEnvironment
      summary: Get an environment
      description: 'The environment with its placements, furniture and occupancy grid (`cells=false` leaves the cells out).'
      parameters:
        - name: cells
          in: query
          required: false
          description: include the occupancy grid cells (default true)
          schema:
            type: boolean
            default: true
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: the environment
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Environment'
        '404':
          $ref: '#/components/responses/NotFound'
        '422':
          $ref: '#/components/responses/Invalid'
        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '304':
          $ref: '#/components/responses/NotModified'
    put:
      tags: [environments]
      operationId: putEnvironment
      summary: Create or replace an environment
      description: The whole environment is replaced; 16 MiB body.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/EnvironmentPut'
            example:
              occupancy_grid: {resolution: 0.5, origin: [0, 0], width: 2, height: 2, cells: [0, 0, 100, -1]}
              furniture:
                - name: table
                  pose: {position: [1, 1, 0.37], orientation: [1, 0, 0, 0]}
                  half_extents: [0.6, 0.4, 0.37]
              objects:
                - type: Cup
                  id: '1'
                  pose: {position: [1, 1, 0.8], orientation: [1, 0, 0, 0]}
      parameters:
        - $ref: '#/components/parameters/IfMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: replaced
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/EnvironmentSummary'
        '201':
          description: created
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/EnvironmentSummary'
        '400':
          $ref: '#/components/responses/BadRequest'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '412':
          $ref: '#/components/responses/PreconditionFailed'
    delete:
      tags: [environments]
      operationId: deleteEnvironment
      summary: Delete an environment
      description: 'Deletes the environment with its placements and map. If-Match guards against deleting a changed one.'
      parameters:
        - $ref: '#/components/parameters/IfMatch'
        - $ref: '#/components/parameters/RequestId'
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '204':
          description: deleted
        '404':
          $ref: '#/components/responses/NotFound'

        '400':
          $ref: '#/components/responses/BadRequest'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '412':
          $ref: '#/components/responses/PreconditionFailed'
  /v1/imports:
    post:
      tags: [imports]
      operationId: importFile
      summary: Import an asr-ros file
      description: |
        The body is the file itself (64 MiB at most), in one transaction:
        - `application/vnd.sqlite3` (or `application/x-sqlite3`, `application/octet-stream`):
          an asr-ros ISM database, current or legacy schema. Recordings become scene
          categories with one demonstration each; models become stored ISM trees, vote for
          vote. A category that already exists is reported in `skipped` and left untouched,
          unless `replace=true`.
        - `application/xml`: a world file (object placements of the environment named by the
          `environment` query parameter; other parts of that environment are kept) or
          `bounding_box_corners.xml` (boxes of object types).
        - `text/plain`: a `.nv.txt` lines-of-sight file for the object type named by `type`.

        Importing the same file twice changes nothing the second time: categories already present
        come back in `skipped` (200, nothing created).

        An asr-ros database may bring at most 1000 scene categories (422 beyond). An import
        that runs longer than the server's `--import-deadline` (600 s by default) is stopped
        with a 503 naming the limit; like every failed import it stores nothing.
      parameters:
        - name: replace
          in: query
          required: false
          description: replace categories that already exist (asr-ros databases)
          schema:
            type: boolean
            default: false
        - name: environment
          in: query
          required: false
          description: environment receiving a world file's placements (required for worlds)
          schema:
            type: string
        - name: offset
          in: query
          required: false
          description: >-
            `x,y,z` in metres (each within ±1000), added to every recorded position of an asr-ros
            database and every placement of a world file: moves a recording made in another
            frame (e.g. the camera's) into the map frame. Model votes are relative and unchanged.
          schema:
            type: string
            pattern: '^[^,]+,[^,]+,[^,]+$'
          example: '0,0,1.41'
        - name: type
          in: query
          required: false
          description: object type of a `.nv.txt` file (required for text/plain)
          schema:
            type: string
        - name: rotation_invariant
          in: query
          required: false
          description: mark the type of a `.nv.txt` file rotation-invariant
          schema:
            type: boolean
            default: false
        - $ref: '#/components/parameters/IdempotencyKey'
        - $ref: '#/components/parameters/RequestId'
      requestBody:
        required: true
        content:
          application/vnd.sqlite3:
            schema:
              type: string
              format: binary
          application/octet-stream:
            schema:
              type: string
              format: binary
          application/xml:
            schema:
              type: string
          text/plain:
            schema:
              type: string
      responses:
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '431':
          $ref: '#/components/responses/HeadersTooLarge'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '200':
          description: nothing new (everything already present)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ImportReport'
        '201':
          description: imported
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ImportReport'
              example:
                kind: asr_ros_database
                categories: [scene_a, scene_b]
                object_types: []
                environments: []
                skipped: []
                counts: {categories: 2, snapshots: 40, observations: 180, isms: 2, votes: 180, object_types: 0, environments: 0}
        '400':
          $ref: '#/components/responses/BadRequest'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/Invalid'
        '503':
          $ref: '#/components/responses/Unavailable'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '409':
          $ref: '#/components/responses/Conflict'
components:
  parameters:
    Limit:
      name: limit
      in: query
      description: items per page
      schema: {type: integer, minimum: 1, maximum: 1000, default: 100}
    After:
      name: after
      in: query
      description: the cursor from the previous page's `next` link
      schema: {type: string}
    IfNoneMatch:
      name: If-None-Match
      in: header
      description: an ETag of an earlier answer; 304 if the representation still has it
      schema: {type: string}
    IfMatch:
      name: If-Match
      in: header
      description: the ETag of the representation this write is based on; 412 if it changed
      schema: {type: string}
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      description: >-
        a client-chosen key (≤ 200 characters): the same key with the same request gets the
        first answer again (header Idempotent-Replayed), with another request a 422; kept a day
      schema: {type: string, maxLength: 200}
    RequestId:
      name: X-Request-Id
      in: header
      description: echoed in the answer and the access log (a new one is made when absent)
      schema: {type: string, maxLength: 64}
    TypeName:
      name: type
      in: path
      required: true
      description: object type name (no `_sub`)
      schema:
        type: string
    CategoryName:
      name: name
      in: path
      required: true
      description: scene category name (no `_sub`)
      schema:
        type: string
    SessionId:
      name: id
      in: path
      required: true
      description: session id
      schema:
        type: string
    JobId:
      name: id
      in: path
      required: true
      description: job id
      schema:
        type: string
  headers:
    Location:
      description: path of the created resource
      schema:
        type: string
  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: |
        An API token (docs/API.md "Authentication"), when the server has tokens configured;
        event streams also take it as the `access_token` query parameter.
  responses:
    RequestTimeout:
      description: >-
        the request (line, headers or body) was not received within the read deadline; sent by the
        HTTP layer before the request reaches any route, so it may answer every operation
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    HeadersTooLarge:
      description: >-
        the request line and headers together exceed 8 KB (a long query string included); sent by
        the HTTP layer before the request reaches any route, so it may answer every operation
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Unauthorized:
      description: no API token, or one the server does not know (the server has tokens configured)
      headers:
        WWW-Authenticate:
          description: Bearer realm="asr"
          schema:
            type: string
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Forbidden:
      description: the token's role (read, operate, admin) does not allow this request
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    BadRequest:
      description: malformed request (JSON syntax, nesting deeper than 64, empty body)
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    NotFound:
      description: no such resource
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    TooManyRequests:
      description: as many sessions run as the server allows (--max-running-sessions); retry after Retry-After seconds
      headers:
        Retry-After:
          description: seconds to wait
          schema:
            type: integer
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Conflict:
      description: conflicts with the current state (e.g. the name exists, the stored-session limit)
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    NotModified:
      description: the representation has the ETag named in If-None-Match (no body)
    NotAcceptable:
      description: the Accept header names no media type this resource is available as
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    PreconditionFailed:
      description: If-Match names no ETag of the current representation (pointer If-Match)
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    RobotUnavailable:
      description: the robot did not answer, or not as the robot protocol says (detail names the call)
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    TooLarge:
      description: body over the route's limit
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    UnsupportedMediaType:
      description: wrong content type
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Invalid:
      description: a field is invalid; `pointer` names it
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          example:
            type: 'urn:asr:problem:invalid-field'
            title: Invalid field
            status: 422
            detail: must not be a zero quaternion
            pointer: /snapshots/0/objects/1/pose/orientation
    InsufficientStorage:
      description: >-
        the disk under the database is full; nothing was stored. A DELETE still succeeds: the
        server keeps room for it beside the database (--disk-reserve-mb)
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Unavailable:
      description: |
        the server is shutting down, the database is busy, the worker queue is full, or the
        computation exceeded the route's compute deadline (the detail names the limit); retry
        after Retry-After seconds
      headers:
        Retry-After:
          description: seconds to wait before retrying (when the server is busy or the work was stopped)
          schema:
            type: integer
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
  schemas:
    Status:
      type: object
      required: [status]
      properties:
        status:
          type: string
    Problem:
      type: object
      description: RFC 9457 problem details
      required: [type, title, status, detail]
      properties:
        type:
          type: string
          description: '`urn:asr:problem:<kind>`'
        title:
          type: string
        status:
          type: integer
        detail:
          type: string
        pointer:
          type: string
          description: JSON pointer of the bad field, or the bad parameter's name
        instance:
          type: string
    Vec3:
      type: array
      items:
        type: number
      minItems: 3
      maxItems: 3
    Pose:
      type: object
      required: [position, orientation]
      additionalProperties: false
      properties:
        position:
          $ref: '#/components/schemas/Vec3'
        orientation:
          type: array
          description: unit quaternion [w, x, y, z]
          items:
            type: number
          minItems: 4
          maxItems: 4
    ObjectObservation:
      type: object
      required: [type, pose]
      additionalProperties: false
      properties:
        type:
          type: string
          minLength: 1
          maxLength: 200
        id:
          type: string
          description: instance id; "" = unknown (matches every id of the type)
          maxLength: 200
        pose:
          $ref: '#/components/schemas/Pose'
        confidence:
          type: number
          minimum: 0
          maximum: 1
          description: detector confidence, informational
        weight:
          type: number
          exclusiveMinimum: 0
          description: weight in ISM scores (default 1)
    ObjectObservationOut:
      type: object
      required: [type, id, pose, confidence, weight]
      additionalProperties: false
      properties:
        type:
          type: string
        id:
          type: string
        pose:
          $ref: '#/components/schemas/Pose'
        confidence:
          type: number
        weight:
          type: number
    ObjectTypePut:
      type: object
      additionalProperties: false
      properties:
        type:
          type: string
          description: must equal the path's type if given
        lines_of_sight:
          type: [array, 'null']
          description: unit vectors in the object frame (normalized on input); null = default
          maxItems: 10000
          items:
            $ref: '#/components/schemas/Vec3'
        bounding_box:
          type: [array, 'null']
          description: the 8 corners in the object frame; null = default cube
          minItems: 8
          maxItems: 8
          items:
            $ref: '#/components/schemas/Vec3'
        detection_seconds:
          type: [number, 'null']
          exclusiveMinimum: 0
          default: 3.0
        mesh:
          type: [string, 'null']
        rotation_invariant:
          type: [boolean, 'null']
          default: false
    ObjectType:
      type: object
      required: [type, lines_of_sight, lines_of_sight_default, bounding_box, bounding_box_default,
                 detection_seconds, mesh, rotation_invariant]
      additionalProperties: false
      properties:
        type:
          type: string
        lines_of_sight:
          type: array
          items:
            $ref: '#/components/schemas/Vec3'
        lines_of_sight_default:
          type: boolean
        bounding_box:
          type: array
          minItems: 8
          maxItems: 8
          items:
            $ref: '#/components/schemas/Vec3'
        bounding_box_default:
          type: boolean
        detection_seconds:
          type: number
        mesh:
          type: string
        rotation_invariant:
          type: boolean
    SceneCategoryCreate:
      type: object
      required: [name]
      additionalProperties: false
      properties:
        name:
          type: string
          minLength: 1
          maxLength: 200
          description: unique; no `_sub`, `/` or control characters
        description:
          type: string
    SceneCategory:
      type: object
      required: [name, description, created_at, demonstration_count, snapshot_count,
                 observation_count, has_model, model_source]
      additionalProperties: false
      properties:
        name:
          type: string
        description:
          type: string
        created_at:
          type: string
          format: date-time
        demonstration_count:
          type: integer
          minimum: 0
        snapshot_count:
          type: integer
          minimum: 0
        observation_count:
          type: integer
          minimum: 0
        has_model:
          type: boolean
        model_source:
          type: [string, 'null']
          enum: [imported, learned, null]
    Snapshot:
      type: object
      required: [objects]
      additionalProperties: false
      properties:
        objects:
          type: array
          maxItems: 1000
          items:
            $ref: '#/components/schemas/ObjectObservation'
    DemonstrationCreate:
      type: object
      required: [snapshots]
      additionalProperties: false
      properties:
        snapshots:
          type: array
          minItems: 1
          maxItems: 100000
          items:
            $ref: '#/components/schemas/Snapshot'
        source:
          type: string
          description: free text, e.g. where it was recorded (default "api")
    DemonstrationSummary:
      type: object
      required: [id, category, source, created_at, snapshot_count, observation_count]
      additionalProperties: false
      properties:
        id:
          type: integer
        category:
          type: string
        source:
          type: string
        created_at:
          type: string
          format: date-time
        snapshot_count:
          type: integer
          minimum: 0
        observation_count:
          type: integer
          minimum: 0
    Demonstration:
      type: object
      required: [id, category, source, created_at, snapshot_count, observation_count, snapshots]
      additionalProperties: false
      properties:
        id:
          type: integer
        category:
          type: string
        source:
          type: string
        created_at:
          type: string
          format: date-time
        snapshot_count:
          type: integer
        observation_count:
          type: integer
        snapshots:
          type: array
          items:
            type: object
            required: [index, objects]
            additionalProperties: false
            properties:
              index:
                type: integer
                minimum: 0
              objects:
                type: array
                items:
                  $ref: '#/components/schemas/ObjectObservationOut'
    TrainerParameters:
      type: object
      additionalProperties: false
      properties:
        trainer:
          type: string
          enum: [heuristic]
          default: heuristic
          description: the heuristic trainer (ALGORITHMS.md §2.4), answered at once
        use_clustering:
          type: boolean
          default: true
          description: false learns one star ISM
        static_break_ratio:
          type: number
          minimum: 0
          maximum: 1
          default: 0.01
        together_ratio:
          type: number
          minimum: 0
          maximum: 1
          default: 0.9
        max_angle_deviation_deg:
          type: number
          exclusiveMinimum: 0
          maximum: 180
          default: 45
        cluster_confidence_min:
          type: number
          minimum: 0
          maximum: 1
          default: 0.7
        skips:
          type: integer
          minimum: 0
          default: 0
          description: train on every (skips+1)-th snapshot
        reference_type:
          type: string
          description: object type to use as the reference of every ISM where present
        reference_rule:
          type: string
          enum: [stable_orientation, original]
          default: stable_orientation
          description: >-
            stable_orientation (ours): the reference of an ISM is chosen among the objects whose
            orientation relative to the others is stable (spread ≤ stable_orientation_deg) and that
            are not rotation-invariant, by the original rule (highest presence, smallest movement);
            original: the original rule alone (ALGORITHMS.md §2.1)
        stable_orientation_deg:
          type: number
          minimum: 0
          maximum: 180
          default: 20
        orientation_breaks:
          type: boolean
          default: true
          description: >-
            the pair heuristic also counts a break when a pair's relative orientation turns by more
            than max_angle_deviation_deg (ours; false: direction breaks only, as the original)
        unfold_flips:
          type: boolean
          default: false
          description: >-
            map orientations detected flipped by about 180° (against a stable partner) back onto
            the majority before learning
    TrackReport:
      type: object
      required: [type, id, orientation_spread_deg, flips, unfolded, rotation_invariant]
      additionalProperties: false
      properties:
        type: {type: string}
        id: {type: string}
        orientation_spread_deg:
          type: [number, 'null']
          description: >-
            median over the partners of the 90th-percentile angle between the object's relative
            orientation and its medoid; null without a partner
        flips:
          type: integer
          minimum: 0
          description: snapshots whose orientation is flipped by about 180°
        unfolded:
          type: integer
          minimum: 0
          description: of those, mapped back before learning (unfold_flips)
        rotation_invariant: {type: boolean}
    CombinatorialParameters:
      type: object
      required: [trainer]
      additionalProperties: false
      description: |
        The relation-topology optimiser (ALGORITHMS.md §2.5; docs/ALGORITHMS.md "Topology
        optimisation"). cost = alpha·FP + beta·work + gamma·prediction error, each normalised
        between the stars and the fully meshed topology.
      properties:
        trainer:
          type: string
          enum: [combinatorial]
        seed:
          type: integer
          minimum: 0
          maximum: 9007199254740992
          default: 1
          description: the test sets, folds and search draw from it; same seed, same tree
        search:
          type: string
          enum: [record_hunt, hill_climbing, annealing]
          default: record_hunt
        start:
          type: string
          enum: [random, best_star]
          default: random
        deadline_s:
          type: number
          minimum: 1
          maximum: 86400
          default: 900
          description: the job fails (nothing stored) when it runs longer
        skips:
          type: integer
          minimum: 0
          maximum: 100000
          default: 0
        alpha:
          type: number
          minimum: 0
          maximum: 1000
          default: 5
        beta:
          type: number
          minimum: 0
          maximum: 1000
          default: 1
        gamma:
          type: number
          minimum: 0
          maximum: 1000
          default: 3
          description: weight of the prediction error (ours; 0 is the original's cost)
        test_sets:
          type: integer
          minimum: 10
          maximum: 10000
          default: 100
        accept:
          type: number
          exclusiveMinimum: 0
          maximum: 1
          default: 0.99
        held_out:
          type: integer
          minimum: 0
          maximum: 1000
          default: 10
        evaluation_snapshots:
          type: integer
          minimum: 4
          maximum: 1000
          default: 20
        predictions:
          type: integer
          minimum: 1
          maximum: 100
          default: 3
        max_levels:
          type: integer
          minimum: 1
          maximum: 10
          default: 3
        max_neighbours:
          type: integer
          minimum: 1
          maximum: 1000
          default: 20
        restarts:
          type: integer
          minimum: 0
          maximum: 100
          default: 0
        record_delta:
          type: number
          minimum: 0
          maximum: 1
          default: 0.02
        temperature:
          type: number
          exclusiveMinimum: 0
          maximum: 1000
          default: 1
        cooling:
          type: number
          exclusiveMinimum: 0
          exclusiveMaximum: 1
          default: 0.85
        cooling_every:
          type: integer
          minimum: 1
          maximum: 1000
          default: 8
        min_temperature:
          type: number
          exclusiveMinimum: 0
          default: 0.005
        max_evaluations:
          type: integer
          minimum: 1
          maximum: 100000
          default: 2000
    TopologyOutcome:
      type: object
      required: [terms, bounds, relations, topologies_evaluated, steps, levels, job]
      additionalProperties: false
      properties:
        job:
          type: string
          description: the job that learnt the model
        terms:
          type: object
          required: [false_positives, work, prediction_error_m, cost]
          additionalProperties: false
          properties:
            false_positives:
              type: integer
              minimum: 0
            work:
              type: number
              minimum: 0
            prediction_error_m:
              type: number
              minimum: 0
            cost:
              type: [number, 'null']
        bounds:
          type: object
          additionalProperties:
            type: array
            minItems: 2
            maxItems: 2
            items:
              type: number
        relations:
          type: array
          items:
            $ref: '#/components/schemas/Relation'
        topologies_evaluated:
          type: integer
          minimum: 0
        steps:
          type: integer
          minimum: 0
        levels:
          type: integer
          minimum: 0
    Relation:
      type: array
      minItems: 2
      maxItems: 2
      items:
        type: object
        required: [type, id]
        additionalProperties: false
        properties:
          type:
            type: string
          id:
            type: string
    Job:
      type: object
      required: [id, kind, category, state, request, progress, result, error, attempts, created_at, started_at, finished_at, links]
      additionalProperties: false
      properties:
        id:
          type: string
        kind:
          type: string
          enum: [learn_model]
        category:
          type: string
        state:
          type: string
          enum: [queued, running, succeeded, failed, cancelled]
        request:
          description: the parameters with their defaults filled in, and deadline_s
          $ref: '#/components/schemas/CombinatorialParameters'
        progress:
          $ref: '#/components/schemas/JobProgress'
        result:
          description: the stored model once the job succeeded, else null
          oneOf:
            - $ref: '#/components/schemas/ModelSummary'
            - type: 'null'
        error:
          description: why the job failed (a problem; 503 for its deadline), else null
          oneOf:
            - $ref: '#/components/schemas/Problem'
            - type: 'null'
        attempts:
          type: integer
          minimum: 0
          description: runs started; more than one when a restart cut a run short
        created_at:
          type: string
          format: date-time
        started_at:
          type: [string, 'null']
          format: date-time
        finished_at:
          type: [string, 'null']
          format: date-time
        links:
          type: object
          required: [self, events, cancel, model]
          additionalProperties: false
          properties:
            self:
              type: string
            events:
              type: string
            cancel:
              type: string
            model:
              type: string
    JobProgress:
      type: object
      required: [phase]
      additionalProperties: false
      properties:
        phase:
          type: string
          enum: [queued, starting, loading, bounds, search, ended]
          description: |
            bounds: evaluating the stars and the fully meshed topology; search: the topology
            search (evaluated, best_cost, … change)
        interrupted:
          type: boolean
          description: a restart cut a run short; the job runs (or ran) again from its request
        elapsed_s:
          type: number
          minimum: 0
        max_evaluations:
          type: integer
        evaluated:
          type: integer
          minimum: 0
        steps:
          type: integer
          minimum: 0
        best_cost:
          type: [number, 'null']
        current_cost:
          type: [number, 'null']
        remaining_s_at_most:
          type: number
          minimum: 0
          description: from the evaluation cap (the search often ends sooner)
    ModelSummary:
      type: object
      required: [category, source, trainer, created_at, parameters, optimisation, relations, relation_count, root, height, ism_count, vote_count, objects, isms]
      additionalProperties: false
      properties:
        category:
          type: string
        source:
          type: string
          enum: [imported, learned]
        trainer:
          description: which trainer learnt the model; null for imported ones
          oneOf:
            - type: string
              enum: [heuristic, combinatorial]
            - type: 'null'
        created_at:
          type: string
          format: date-time
        parameters:
          description: |
            the trainer parameters of a learned model (for the combinatorial trainer with the
            outcome of its search and the job that ran it); null for imported ones
          anyOf:
            - $ref: '#/components/schemas/TrainerParameters'
            - $ref: '#/components/schemas/CombinatorialParameters'
            - type: 'null'
        optimisation:
          description: what the combinatorial trainer's search found, and its job; null otherwise
          oneOf:
            - $ref: '#/components/schemas/TopologyOutcome'
            - type: 'null'
        relations:
          type: array
          description: |
            the relations the tree models (its topology): in every ISM each member with the
            reference, child ISMs standing for their reference object; each pair once
          items:
            $ref: '#/components/schemas/Relation'
        relation_count:
          type: integer
          minimum: 0
        root:
          type: string
        height:
          type: integer
          minimum: 0
        ism_count:
          type: integer
          minimum: 1
        vote_count:
          type: integer
          minimum: 0
        objects:
          type: array
          description: the leaf objects of the tree with their number of occurrences
          items:
            type: object
            required: [type, id, occurrences]
            additionalProperties: false
            properties:
              type:
                type: string
              id:
                type: string
              occurrences:
                type: integer
                minimum: 1
        tracks:
          type: array
          description: only in the answer to learning — what the trainer measured per object
          items:
            $ref: '#/components/schemas/TrackReport'
        isms:
          type: array
          items:
            type: object
            required: [name, expected_max_weight, height, reference, members, vote_count]
            additionalProperties: false
            properties:
              name:
                type: string
              expected_max_weight:
                type: integer
                minimum: 1
              height:
                type: integer
                minimum: 0
              reference:
                oneOf:
                  - type: object
                    required: [type, id]
                    additionalProperties: false
                    properties:
                      type:
                        type: string
                      id:
                        type: string
                  - type: 'null'
              members:
                type: array
                items:
                  type: object
                  required: [type, id, virtual, vote_count]
                  additionalProperties: false
                  properties:
                    type:
                      type: string
                    id:
                      type: string
                    virtual:
                      type: boolean
                      description: the member stands for a sub-ISM's reference
                    vote_count:
                      type: integer
              vote_count:
                type: integer
    RecognizeRequest:
      type: object
      required: [objects]
      additionalProperties: false
      properties:
        objects:
          type: array
          maxItems: 1000
          items:
            $ref: '#/components/schemas/ObjectObservation'
        categories:
          type: array
          maxItems: 1000
          description: categories to evaluate (default every category with a model)
          items:
            type: string
        rater:
          type: string
          enum: [simple, apo]
          default: apo
        bin_size:
          type: number
          minimum: 0.01
          maximum: 10
          default: 0.1
          description: >-
            accumulator bin size in metres. Smaller bins multiply the work (almost every vote
            its own bin); a recognition that would keep more than 20,000 results per tree or
            cast more than 1,000,000 votes in one ISM is refused with 422 naming this field
        max_projection_angle_deg:
          type: number
          exclusiveMinimum: 0
          maximum: 180
          default: 30
        max_results_per_category:
          type: integer
          minimum: 0
          maximum: 5000
          default: 0
          description: >-
            0 = every instance; an answer holds at most 5000 instances (a request whose answer
            would hold more is a 422 naming this field)
        min_confidence:
          type: number
          minimum: 0
          maximum: 1
          default: 0
          description: >-
            acceptance threshold: only instances of at least this confidence are answered, and the
            search skips what cannot reach it (0 = every instance)
    SceneInstance:
      type: object
      required: [id, category, confidence, complete, reference_pose, objects, missing, sub_instances]
      additionalProperties: false
      properties:
        id:
          type: string
          description: value id — equal instances from different recognitions have equal ids
        category:
          type: string
          description: the category (for sub-instances, the sub-ISM's name)
        confidence:
          type: number
          minimum: 0
          maximum: 1
        complete:
          type: boolean
          description: every leaf occurrence of the (sub)tree is matched
        reference_pose:
          $ref: '#/components/schemas/Pose'
        objects:
          type: array
          description: the observed objects the instance consists of
          items:
            type: object
            required: [type, id, pose, score]
            additionalProperties: false
            properties:
              type:
                type: string
              id:
                type: string
              pose:
                $ref: '#/components/schemas/Pose'
              score:
                type: number
        missing:
          type: array
          description: objects of the (sub)tree that were not matched
          items:
            type: object
            required: [type, id]
            additionalProperties: false
            properties:
              type:
                type: string
              id:
                type: string
        sub_instances:
          type: array
          items:
            $ref: '#/components/schemas/SceneInstance'
    RecognizeResponse:
      type: object
      required: [instances, categories_evaluated, statistics, elapsed_ms]
      additionalProperties: false
      properties:
        instances:
          type: array
          items:
            $ref: '#/components/schemas/SceneInstance'
        categories_evaluated:
          type: array
          description: categories with a member type among the objects
          items:
            type: string
        statistics:
          type: object
          required: [votes_cast, bins, origins_evaluated, support_tests, results, most_ism_results]
          additionalProperties: false
          properties:
            votes_cast:
              type: integer
            bins:
              type: integer
            origins_evaluated:
              type: integer
            support_tests:
              type: integer
            results:
              type: integer
              description: >-
                results of all ISMs of the trees (instances and sub-instances; with
                `min_confidence`, a root ISM's bins that cannot reach it are not searched)
            most_ism_results:
              type: integer
              description: the most results one ISM had (bounded, see `bin_size`)
        elapsed_ms:
          type: number
          minimum: 0
    InstanceInput:
      type: object
      description: an instance as /v1/recognize returns it (only these fields are used)
      required: [category, confidence, reference_pose, missing]
      additionalProperties: false
      properties:
        id:
          type: string
        category:
          type: string
        confidence:
          type: number
          minimum: 0
          maximum: 1
        complete:
          type: boolean
        reference_pose:
          $ref: '#/components/schemas/Pose'
        objects:
          type: array
          items:
            type: object
        missing:
          type: array
          items:
            type: object
            required: [type]
            additionalProperties: false
            properties:
              type:
                type: string
              id:
                type: string
        sub_instances:
          type: array
          items:
            type: object
    PredictRequest:
      type: object
      additionalProperties: false
      description: exactly one of `objects` and `instances`
      properties:
        objects:
          type: array
          maxItems: 1000
          items:
            $ref: '#/components/schemas/ObjectObservation'
        instances:
          type: array
          maxItems: 1000
          items:
            $ref: '#/components/schemas/InstanceInput'
        categories:
          type: array
          description: categories to recognize with (objects only; default every model)
          items:
            type: string
        sample_size:
          type: integer
          minimum: 1
          maximum: 10000
          default: 20
          description: n_r, the number of draws (sample_size × predictions_per_object ≤ 1000000)
        predictions_per_object:
          type: integer
          minimum: 1
          maximum: 10000
          description: predictions per draw and missing object (default ⌈L_S/k_S⌉)
        equal_per_category:
          type: boolean
          default: true
          description: preselect the same number of instances per category
        seed:
          type: integer
          minimum: 0
          default: 1
        rater:
          type: string
          enum: [simple, apo]
        bin_size:
          type: number
          minimum: 0.01
          maximum: 10
        max_projection_angle_deg:
          type: number
          exclusiveMinimum: 0
          maximum: 180
        min_confidence:
          type: number
          minimum: 0
          maximum: 1
    Prediction:
      type: object
      required: [type, id, pose, category, instance_id, path_length, lines_of_sight]
      additionalProperties: false
      properties:
        type:
          type: string
        id:
          type: string
        pose:
          $ref: '#/components/schemas/Pose'
        category:
          type: string
        instance_id:
          type: string
          description: the instance it was predicted from
        path_length:
          type: integer
          minimum: 1
          description: ISMs from the root to the one holding the object
        lines_of_sight:
          type: array
          description: the type's lines of sight in world coordinates (defaults for unknown types)
          items:
            type: object
            required: [direction, active]
            additionalProperties: false
            properties:
              direction:
                $ref: '#/components/schemas/Vec3'
              active:
                type: boolean
    PredictResponse:
      type: object
      required: [predictions, sampled_instances, remaining_instances, compositions, recognition_ms, prediction_ms, elapsed_ms]
      additionalProperties: false
      properties:
        predictions:
          type: array
          items:
            $ref: '#/components/schemas/Prediction'
        sampled_instances:
          type: array
          items:
            type: object
            required: [id, category, confidence, draws]
            additionalProperties: false
            properties:
              id:
                type: string
              category:
                type: string
              confidence:
                type: number
              draws:
                type: integer
                minimum: 1
        remaining_instances:
          type: array
          items:
            type: object
            required: [id, category, confidence]
            additionalProperties: false
            properties:
              id:
                type: string
              category:
                type: string
              confidence:
                type: number
        compositions:
          type: integer
          description: pose compositions done (path length × predictions)
        recognition_ms:
          type: number
        prediction_ms:
          type: number
        elapsed_ms:
          type: number
    RobotConfiguration:
      type: object
      required: [x, y, theta]
      additionalProperties: false
      properties:
        x:
          type: number
          description: base x, metres
        y:
          type: number
        theta:
          type: number
          description: base yaw, radians
        pan:
          type: number
          default: 0
          description: radians, positive turns the head counter-clockwise
        tilt:
          type: number
          default: 0
          description: radians, positive looks up
    NbvPrediction:
      type: object
      required: [type, pose]
      additionalProperties: false
      description: a prediction as /v1/predict returns it
      properties:
        type:
          type: string
        id:
          type: string
        pose:
          $ref: '#/components/schemas/Pose'
        category:
          type: string
        instance_id:
          type: string
        path_length:
          type: integer
        lines_of_sight:
          type: array
          description: world-frame lines with active flags (default the type's lines, all active)
          items:
            type: object
            required: [direction]
            additionalProperties: false
            properties:
              direction:
                $ref: '#/components/schemas/Vec3'
              active:
                type: boolean
                default: true
    NbvParameters:
      type: object
      additionalProperties: false
      properties:
        fovx_deg: {type: number, default: 30}
        fovy_deg: {type: number, default: 20}
        ncp_m: {type: number, default: 0.4}
        fcp_m: {type: number, default: 1.5}
        frustum_mode:
          type: string
          enum: [intersection, left, right, union]
          default: intersection
        normal_angle_deg: {type: number, default: 45}
        update_angle_deg: {type: number, default: 45}
        w_utility: {type: number, default: 60}
        w_base: {type: number, default: 135}
        w_pan: {type: number, default: 1}
        w_tilt: {type: number, default: 1}
        w_rot: {type: number, default: 10}
        w_recog: {type: number, default: 10}
        sigma_m: {type: number, default: 2.0}
        hex_radius_m: {type: number, default: 0.15, minimum: 0.01, maximum: 5}
        min_hex_radius_m:
          type: number
          default: 0.01
          minimum: 0.001
          description: at most hex_radius_m
        orientation_samples: {type: integer, default: 384}
        rating_epsilon: {type: number, default: 0.01}
        max_iterations: {type: integer, default: 20}
        occupancy_threshold: {type: integer, default: 40}
        min_utility: {type: number, default: 0.1}
        deactivated_ratio_remove: {type: number, default: 0.8}
        pan_min_deg: {type: number, default: -20}
        pan_max_deg: {type: number, default: 20}
        tilt_min_deg: {type: number, default: -45}
        tilt_max_deg: {type: number, default: 25}
        detection_seconds:
          type: object
          description: detection time per type (default the object type's, else 3 s)
          additionalProperties:
            type: number
    NbvRequest:
      type: object
      required: [predictions, robot]
      additionalProperties: false
      properties:
        predictions:
          type: array
          minItems: 1
          maxItems: 50000
          items:
            $ref: '#/components/schemas/NbvPrediction'
        robot:
          $ref: '#/components/schemas/RobotConfiguration'
        environment:
          type: string
          description: environment whose occupancy grid prunes positions
        used_views:
          type: array
          items:
            type: object
            required: [pose, object_types]
            additionalProperties: false
            properties:
              pose:
                $ref: '#/components/schemas/Pose'
              object_types:
                type: array
                items:
                  type: string
        parameters:
          $ref: '#/components/schemas/NbvParameters'
    NbvResponse:
      type: object
      required: [found, reason, view, configuration, object_types, utility, utility_max, rating, inverse_costs,
                 iterations, candidates_evaluated, predictions_used, elapsed_ms]
      additionalProperties: false
      properties:
        found:
          type: boolean
        reason:
          type: [string, 'null']
          enum: [null, no_active_predictions, no_orientation_within_tilt_limits, predictions_outside_map,
                 no_view_with_utility, no_reachable_view, utility_below_minimum]
          description: why no view was found (null when found)
        view:
          oneOf:
            - type: object
              required: [pose, frustum, left_camera, right_camera]
              additionalProperties: false
              properties:
                pose:
                  $ref: '#/components/schemas/Pose'
                frustum:
                  type: object
                  required: [fovx_deg, fovy_deg, ncp_m, fcp_m]
                  additionalProperties: false
                  properties:
                    fovx_deg: {type: number}
                    fovy_deg: {type: number}
                    ncp_m: {type: number}
                    fcp_m: {type: number}
                left_camera:
                  $ref: '#/components/schemas/Pose'
                right_camera:
                  $ref: '#/components/schemas/Pose'
            - type: 'null'
        configuration:
          oneOf:
            - $ref: '#/components/schemas/RobotConfiguration'
            - type: 'null'
        object_types:
          type: array
          items:
            type: string
        utility:
          type: number
        utility_max:
          type: number
        rating:
          type: number
          minimum: 0
          maximum: 1
        inverse_costs:
          type: object
          required: [base_translation, base_rotation, ptu, recognition]
          additionalProperties: false
          properties:
            base_translation: {type: number}
            base_rotation: {type: number}
            ptu: {type: number}
            recognition: {type: number}
        iterations:
          type: integer
        candidates_evaluated:
          type: integer
          description: >-
            views (camera position × orientation) rated over all refinement steps; views whose
            upper bound could not change the result are not rated and not counted
        predictions_used:
          type: integer
        elapsed_ms:
          type: number
    InvalidateRequest:
      type: object
      required: [predictions, object_types]
      additionalProperties: false
      properties:
        predictions:
          type: array
          items:
            $ref: '#/components/schemas/NbvPrediction'
        view:
          $ref: '#/components/schemas/Pose'
        configuration:
          $ref: '#/components/schemas/RobotConfiguration'
        object_types:
          type: array
          items:
            type: string
        parameters:
          $ref: '#/components/schemas/NbvParameters'
    SimDetector:
      type: object
      description: |
        sim: how the simulated detector errs (docs/ALGORITHMS.md "Simulated sensing"). A preset,
        then the fields that override it. `original` is asr-ros's fake recognizer: position noise
        σ 5 mm and orientation noise σ 0.02 rad per axis, 1 % invalid poses. Each detection
        request is seeded by the session's seed: the same seed, the same errors.
      additionalProperties: false
      properties:
        preset: {type: string, enum: [perfect, original], default: original}
        position_noise_m: {type: number, minimum: 0, maximum: 0.5, description: σ per axis}
        orientation_noise_rad: {type: number, minimum: 0, maximum: 1, description: σ of each of three small rotations}
        invalid_pose_probability:
          type: number
          minimum: 0
          maximum: 1
          description: a detection with a wrong pose (any orientation, the position up to 0.2 m off)
        miss_probability: {type: number, minimum: 0, maximum: 1, description: a visible object missed anywhere in the view}
        edge_miss_probability:
          type: number
          minimum: 0
          maximum: 1
          description: 'added towards the edge of what the camera sees well: p = miss + edge · (1 − u), u the planner''s utility u_a·u_d·u_n of the object'
        false_positive_rate:
          type: number
          minimum: 0
          maximum: 1
          description: per detection request, one detection of a searched type (an id the world holds) at a random place in the view
        range_m:
          type: object
          maxProperties: 1000
          description: per object type, the farthest distance from the camera it is detected at
          additionalProperties: {type: number, minimum: 0, maximum: 100}
    SimMotion:
      type: object
      description: 'sim: how far the base and the PTU stop from their goal (normal, σ); the session plans from where the robot says it is'
      additionalProperties: false
      properties:
        base_position_noise_m: {type: number, minimum: 0, maximum: 1, default: 0}
        base_orientation_noise_rad: {type: number, minimum: 0, maximum: 1, default: 0}
        ptu_noise_rad: {type: number, minimum: 0, maximum: 1, default: 0}
    SessionRequest:
      type: object
      required: [environment, robot]
      additionalProperties: false
      properties:
        environment:
          type: string
          description: the environment (its object placements are what the simulator detects; its map prunes)
        categories:
          type: array
          description: |
            scene categories to decide on (default every category with a model when the session is
            created; a category learned later does not join it). At least one when given.
          minItems: 1
          items:
            type: string
        robot:
          type: object
          description: |
            The robot adapter. `sim`: the simulated MILD in-process, detecting the environment's
            object placements (needs `start`). `http`: a robot-side bridge serving the robot
            protocol (`robot-protocol.yaml`) at `url` — `asr-server sim-robot`, the ROS 1
            bridge, or a robot's own service; calls time out after `timeout_s` and are retried
            `retries` times. `external`: the client performs the robot's commands — the session
            shows the `pending` command and waits for `POST .../robot-results` (`start`
            optional: without it the first command asks where the robot is; `capabilities`
            optional, MILD's by default; `timeout_s` per command, default 3600).
          required: [adapter]
          additionalProperties: false
          properties:
            adapter:
              type: string
              enum: [sim, http, external]
            start:
              $ref: '#/components/schemas/RobotConfiguration'
            url:
              type: string
              description: 'http: the bridge, e.g. http://127.0.0.1:8090'
            timeout_s:
              type: number
              exclusiveMinimum: 0
              maximum: 86400
              description: 'http: per call (default 10); external: per command (default 3600)'
            retries:
              type: integer
              minimum: 0
              maximum: 10
              default: 2
              description: 'http: further attempts of a call that got no answer (with backoff)'
            capabilities:
              $ref: './robot-protocol.yaml#/components/schemas/Capabilities'
            detector:
              $ref: '#/components/schemas/SimDetector'
            motion:
              $ref: '#/components/schemas/SimMotion'
        mode:
          type: string
          enum: [combined, indirect, direct]
          default: combined
        limits:
          type: object
          additionalProperties: false
          properties:
            max_views: {type: integer, minimum: 0, default: 200}
            max_robot_seconds: {type: number, minimum: 0, default: 7200}
            max_wall_seconds: {type: number, minimum: 0, default: 1800}
        required_scenes:
          type: array
          description: success predicate, AND over the groups; a group holds if one of its categories is complete with at least min_confidence
          items:
            type: object
            additionalProperties: false
            properties:
              category: {type: string}
              categories:
                type: array
                items: {type: string}
              min_confidence: {type: number, minimum: 0, maximum: 1}
        seed:
          type: integer
          minimum: 0
          default: 1
        rater:
          type: string
          enum: [simple, apo]
          default: apo
        sample_size:
          type: integer
          minimum: 1
          maximum: 10000
          default: 20
        confirmations:
          type: integer
          minimum: 1
          maximum: 5
          description: |
            detections a found object needs before a success may rest on it. Absent: chosen by
            the robot — 1 (the seed's: one is enough) for a robot whose detections are the truth
            (capability exact_detector: a sim robot without sensing errors), 2 for every other.
            With 2 the session searches an object found once again wherever a view sees it and
            looks at the unconfirmed ones before it ends in success (from where each was first
            seen when no view of them is planned); one that a view searched for and should have
            seen but did not detect is dropped (a false positive or a wrong pose); one still
            unconfirmed after that is set aside until one more detection at its place confirms
            it, and its key is searched again: a success never rests on an unconfirmed object (docs/PERFORMANCE.md "Under realistic sensing").
        initial_detection:
          type: boolean
          default: true
    SessionListItem:
      type: object
      required: [id, environment, state, outcome, steps, created_at, updated_at]
      additionalProperties: false
      properties:
        id: {type: string}
        environment: {type: string, description: the environment the session searches}
        state: {type: string}
        outcome: {type: [string, 'null']}
        steps: {type: integer}
        created_at: {type: string}
        updated_at: {type: string}
    Session:
      type: object
      required: [id, state, outcome, reason, running, interrupted, resumable, pending, steps, found_objects,
                 missing_objects, required_scenes, instances, views, predictions, statistics, request]
      additionalProperties: false
      properties:
        id:
          type: string
        state:
          type: string
          enum: [OBJECT_SEARCH_INIT, INITIAL_DETECTION, DIRECT_SEARCH, SCENE_RECOGNITION, OBJECT_POSE_PREDICTION,
                 NBV_SET_POINT_CLOUD, NEXT_BEST_VIEW_CALC, MOVE_ROBOT_TO_VIEW, OBJECT_DETECTION,
                 UPDATE_POSE_PREDICTIONS, FINISHED]
        outcome:
          type: [string, 'null']
          enum: [found_all_objects, found_all_required_scenes, no_predictions_left, nowhere_left_to_search,
                 limit_reached, aborted, null]
        reason:
          type: [string, 'null']
          description: e.g. the limit that ended it, or why it was aborted
        running:
          type: boolean
          description: a run (or a step) is in progress
        interrupted:
          type: boolean
          description: >-
            a run was in progress when the server stopped or was killed and has not gone on yet
            (the server resumes such runs at start unless started with --no-resume); `run`
            continues it
        resumable:
          type: boolean
          description: >-
            `run` or `step` continues where the session stopped: the robot failed (outcome
            aborted, reason robot_…) or the session was interrupted
        pending:
          description: the robot command the session waits for (adapter external), else null
          oneOf:
            - $ref: '#/components/schemas/RobotCommand'
            - type: 'null'
        steps:
          type: integer
        found_objects:
          type: array
          items:
            $ref: '#/components/schemas/ObjectObservationOut'
        missing_objects:
          type: array
          description: >-
            objects of the session's categories not found yet (`count` of the key still
            missing); empty when the session ended with found_all_objects
          items:
            type: object
            required: [type, id, count]
            additionalProperties: false
            properties:
              type: {type: string}
              id: {type: string}
              count: {type: integer, minimum: 1}
        required_scenes:
          type: array
          description: >-
            each group of the request's `required_scenes` with whether it is met (one of its
            categories has all objects found and a confidence ≥ `min_confidence`) and, when not,
            how far its best category is from it; a session that ended with `limit_reached` says
            here which predicate was missed and by how much
          items:
            type: object
            required: [categories, min_confidence, met, best, confidence_short_by]
            additionalProperties: false
            properties:
              categories:
                type: array
                items: {type: string}
              min_confidence: {type: number}
              met: {type: boolean}
              best:
                description: the group's category closest to meeting it (null before any recognition)
                oneOf:
                  - type: object
                    required: [category, confidence, all_found]
                    additionalProperties: false
                    properties:
                      category: {type: string}
                      confidence: {type: number}
                      all_found: {type: boolean}
                  - type: 'null'
              confidence_short_by:
                type: number
                minimum: 0
                description: min_confidence minus the best confidence, at least 0
        instances:
          type: object
          description: per category, its best instance of the last recognition
          additionalProperties:
            type: object
            required: [confidence, all_found, instance_complete, best]
            additionalProperties: false
            properties:
              confidence: {type: number}
              all_found: {type: boolean}
              instance_complete: {type: boolean}
              best:
                oneOf:
                  - type: object
                    required: [id, confidence, reference_pose]
                    additionalProperties: false
                    properties:
                      id: {type: string}
                      confidence: {type: number}
                      reference_pose:
                        $ref: '#/components/schemas/Pose'
                  - type: 'null'
        views:
          type: array
          items:
            type: object
            required: [pose, searched_types, found_types, robot_seconds]
            additionalProperties: false
            properties:
              pose:
                $ref: '#/components/schemas/Pose'
              searched_types:
                type: array
                items: {type: string}
              found_types:
                type: array
                items: {type: string}
              robot_seconds: {type: number}
        predictions:
          type: integer
          description: predictions in the current cloud
        statistics:
          type: object
          required: [views, robot_seconds, distance_m, compute_ms]
          additionalProperties: false
          properties:
            views: {type: integer}
            robot_seconds: {type: number}
            distance_m: {type: number}
            compute_ms:
              type: object
              additionalProperties: {type: number}
        request:
          $ref: '#/components/schemas/SessionRequest'
    RobotCommand:
      type: object
      required: [id, kind]
      additionalProperties: false
      properties:
        id: {type: string, description: the command_id of its result}
        kind:
          type: string
          enum: [state, move, detect]
        goal:
          $ref: '#/components/schemas/RobotConfiguration'
        types:
          type: array
          items: {type: string}
    RobotResult:
      type: object
      required: [command_id, result]
      additionalProperties: false
      properties:
        command_id: {type: string, maxLength: 100}
        result:
          type: object
          description: exactly one of the fields
          additionalProperties: false
          properties:
            state:
              $ref: './robot-protocol.yaml#/components/schemas/State'
            move:
              $ref: './robot-protocol.yaml#/components/schemas/MoveResult'
            detect:
              $ref: './robot-protocol.yaml#/components/schemas/DetectionResult'
            failure:
              type: object
              required: [kind, message]
              additionalProperties: false
              properties:
                kind:
                  type: string
                  enum: [robot_unavailable, robot_error]
                message: {type: string}
    SessionEvent:
      type: object
      required: [id, kind, from_state, to_state, message, created_at, details]
      additionalProperties: false
      properties:
        id: {type: integer}
        kind:
          type: string
          enum: [transition, robot, view, detection, recognition, prediction, outcome]
        from_state: {type: string}
        to_state: {type: string}
        message: {type: string}
        created_at: {type: string}
        details:
          $ref: '#/components/schemas/SessionEventDetails'
    SessionEventDetails:
      type: object
      description: |
        What the event shows, for viewers (docs/API.md "Session events"); only the fields that
        apply. Events stored before schema version 5 have `{}`.
      additionalProperties: false
      properties:
        robot_seconds:
          type: number
          description: the session's robot time when the event happened
        configuration:
          $ref: '#/components/schemas/RobotConfiguration'
        view:
          $ref: '#/components/schemas/Pose'
        cameras:
          type: array
          description: the left and right camera poses of `view`
          items:
            $ref: '#/components/schemas/Pose'
        types:
          type: array
          description: the object types searched (detection) or to search (view)
          items: {type: string}
        found:
          type: array
          description: the objects a detection accepted
          items:
            $ref: '#/components/schemas/ObjectObservation'
        confidences:
          type: object
          description: recognition, per category the best instance's confidence
          additionalProperties: {type: number}
        complete:
          type: array
          description: recognition, the categories whose best instance is complete
          items: {type: string}
        cloud:
          type: object
          description: |
            prediction, the cloud the planner gets (millimetre precision): `types` once,
            `points` as [type index, x, y, z, active-line mask] and `lines` the lines of sight
            of each point as world directions (bit i of the mask = line i active)
          required: [types, points, lines]
          additionalProperties: false
          properties:
            types:
              type: array
              items: {type: string}
            points:
              type: array
              items:
                type: array
                items: {type: number}
                minItems: 5
                maxItems: 5
            lines:
              type: array
              items:
                type: array
                items:
                  type: array
                  items: {type: number}
                  minItems: 3
                  maxItems: 3
        active_lines:
          type: array
          description: a view planned by NBV, per point of the last cloud the active-line mask
          items: {type: integer, minimum: 0}
        planned:
          type: object
          description: a view planned by NBV, its rating
          required: [utility, utility_max, rating, costs, iterations, candidates_evaluated, predictions_used]
          additionalProperties: false
          properties:
            utility: {type: number}
            utility_max: {type: number}
            rating: {type: number}
            costs:
              type: object
              required: [base_translation, base_rotation, ptu, recognition]
              additionalProperties: false
              properties:
                base_translation: {type: number}
                base_rotation: {type: number}
                ptu: {type: number}
                recognition: {type: number}
            iterations: {type: integer}
            candidates_evaluated: {type: integer}
            predictions_used: {type: integer}
        frustum:
          type: object
          description: the robot event at the start, the camera frustum
          required: [fovx_deg, fovy_deg, ncp_m, fcp_m]
          additionalProperties: false
          properties:
            fovx_deg: {type: number}
            fovy_deg: {type: number}
            ncp_m: {type: number}
            fcp_m: {type: number}
    OccupancyGrid:
      type: object
      required: [resolution, origin, width, height, cells]
      additionalProperties: false
      description: |
        ROS OccupancyGrid conventions: cells row-major from the origin (row 0 at the bottom,
        the smallest y), values 0 (free) … 100 (occupied), −1 unknown.
      properties:
        resolution:
          type: number
          exclusiveMinimum: 0
          description: metres per cell
        origin:
          type: array
          description: world position [x, y] of the corner of cell (0, 0)
          items:
            type: number
          minItems: 2
          maxItems: 2
        width:
          type: integer
          minimum: 1
        height:
          type: integer
          minimum: 1
        cells:
          type: array
          items:
            type: integer
            minimum: -1
            maximum: 100
    OccupancyGridInfo:
      type: object
      required: [resolution, origin, width, height]
      additionalProperties: false
      properties:
        resolution:
          type: number
        origin:
          type: array
          items:
            type: number
          minItems: 2
          maxItems: 2
        width:
          type: integer
        height:
          type: integer
        cells:
          type: array
          items:
            type: integer
    Furniture:
      type: object
      required: [name, pose, half_extents]
      additionalProperties: false
      properties:
        name:
          type: string
        pose:
          $ref: '#/components/schemas/Pose'
        half_extents:
          $ref: '#/components/schemas/Vec3'
    ObjectPlacement:
      type: object
      required: [type, pose]
      additionalProperties: false
      properties:
        type:
          type: string
        id:
          type: string
        pose:
          $ref: '#/components/schemas/Pose'
        mesh:
          type: string
    EnvironmentPut:
      type: object
      additionalProperties: false
      properties:
        name:
          type: string
          description: must equal the path's name if given
        occupancy_grid:
          oneOf:
            - $ref: '#/components/schemas/OccupancyGrid'
            - type: 'null'
        furniture:
          type: array
          items:
            $ref: '#/components/schemas/Furniture'
        objects:
          type: array
          description: true object placements, used by the simulated robot
          items:
            $ref: '#/components/schemas/ObjectPlacement'
    Environment:
      type: object
      required: [name, occupancy_grid, furniture, objects]
      additionalProperties: false
      properties:
        name:
          type: string
        occupancy_grid:
          oneOf:
            - $ref: '#/components/schemas/OccupancyGridInfo'
            - type: 'null'
        furniture:
          type: array
          items:
            $ref: '#/components/schemas/Furniture'
        objects:
          type: array
          items:
            type: object
            required: [type, id, pose, mesh]
            additionalProperties: false
            properties:
              type:
                type: string
              id:
                type: string
              pose:
                $ref: '#/components/schemas/Pose'
              mesh:
                type: string
    EnvironmentSummary:
      type: object
      required: [name, created_at, occupancy_grid, furniture_count, object_count]
      additionalProperties: false
      properties:
        name:
          type: string
        created_at:
          type: string
          format: date-time
        occupancy_grid:
          oneOf:
            - type: object
              required: [width, height, resolution]
              additionalProperties: false
              properties:
                width:
                  type: integer
                height:
                  type: integer
                resolution:
                  type: number
            - type: 'null'
        furniture_count:
          type: integer
          minimum: 0
        object_count:
          type: integer
          minimum: 0
    ImportReport:
      type: object
      required: [kind, categories, object_types, environments, skipped, counts]
      additionalProperties: false
      properties:
        kind:
          type: string
          enum: [asr_ros_database, world, bounding_boxes, lines_of_sight, ros_map, mixed]
        categories:
          type: array
          description: categories created (or replaced)
          items:
            type: string
        object_types:
          type: array
          description: object types created or updated
          items:
            type: string
        environments:
          type: array
          description: environments created or updated
          items:
            type: string
        skipped:
          type: array
          description: categories already present and left untouched
          items:
            type: string
        counts:
          type: object
          required: [categories, snapshots, observations, isms, votes, object_types, environments]
          additionalProperties: false
          properties:
            categories:
              type: integer
            snapshots:
              type: integer
            observations:
              type: integer
            isms:
              type: integer
            votes:
              type: integer
            object_types:
              type: integer
            environments:
              type: integer
