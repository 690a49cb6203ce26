# One Catch2 main, compiled once and linked into every test binary. Every discovered test runs
# with -w NoTests: a name ctest cannot pass through (a ';' splits it) fails instead of passing
# without running anything.
find_package(Catch2 2 REQUIRED)
include(Catch)
add_library(asr_catch_main OBJECT support/catch_main.cpp)
target_link_libraries(asr_catch_main PUBLIC Catch2::Catch2)

# Paths the tests read: the data vendored in the repository (data/asr-ros, data/asr-ros-objects)
# and the bundled spec. ASR_DATA_DIR may point at another folder of the same layout.
set(ASR_DATA_DIR "${CMAKE_SOURCE_DIR}/data" CACHE PATH "folder holding asr-ros/ and asr-ros-objects/")
set(ASR_TEST_DEFINES
  ASR_DATA_DIR="${ASR_DATA_DIR}"
  ASR_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  ASR_BINARY_DIR="${CMAKE_BINARY_DIR}")

add_executable(unit_engine
  unit/engine/test_geometry.cpp
  unit/engine/test_scene.cpp
  unit/engine/test_ism_model.cpp
  unit/engine/test_ism.cpp
  unit/engine/test_prediction.cpp
  unit/engine/test_nbv.cpp
  unit/engine/test_executor.cpp
  unit/engine/test_world_model.cpp
  unit/engine/test_coverage_search.cpp
  unit/engine/test_orientation.cpp
  unit/engine/test_topology.cpp
)
target_link_libraries(unit_engine PRIVATE asr_catch_main asr_engine)
target_compile_definitions(unit_engine PRIVATE ${ASR_TEST_DEFINES})
catch_discover_tests(unit_engine TEST_PREFIX "unit_engine: " EXTRA_ARGS -w NoTests)

add_executable(unit_storage
  support/temp_dir.cpp
  support/command.cpp
  support/test_database.cpp
  unit/storage/test_database.cpp
  unit/storage/test_stores.cpp
  unit/storage/test_fleet_store.cpp
  unit/storage/test_import.cpp
)
target_link_libraries(unit_storage PRIVATE asr_catch_main asr_storage SQLite::SQLite3)
target_compile_definitions(unit_storage PRIVATE ${ASR_TEST_DEFINES})
catch_discover_tests(unit_storage TEST_PREFIX "unit_storage: " EXTRA_ARGS -w NoTests)

# codec/: the JSON vocabulary both edges share.
add_executable(unit_codec unit/codec/test_field_table.cpp)
target_link_libraries(unit_codec PRIVATE asr_catch_main asr_codec)
catch_discover_tests(unit_codec TEST_PREFIX "unit_codec: " EXTRA_ARGS -w NoTests)

# The application services (server/service) on their own: SQLite files, recordings, no server.
add_executable(unit_service
  support/temp_dir.cpp
  unit/service/test_services.cpp
)
target_link_libraries(unit_service PRIVATE asr_catch_main asr_server_lib)
target_compile_definitions(unit_service PRIVATE ${ASR_TEST_DEFINES})
catch_discover_tests(unit_service TEST_PREFIX "unit_service: " EXTRA_ARGS -w NoTests)

# A test binary that runs the real asr-server over HTTP on loopback (the support files for
# that, the contract validator, the server's path); its tests are listed as "PREFIX: name".
function(asr_http_test_binary name prefix)
  add_executable(${name}
    support/temp_dir.cpp
    support/http_client.cpp
    support/test_server.cpp
    support/command.cpp
    contract/openapi_validator.cpp
    ${ARGN})
  target_link_libraries(${name} PRIVATE asr_catch_main asr_server_lib)
  target_compile_definitions(${name} PRIVATE ${ASR_TEST_DEFINES}
    ASR_SERVER_BIN="$<TARGET_FILE:asr-server>"
    ASR_OPENAPI_JSON="${CMAKE_BINARY_DIR}/openapi.json"
    ASR_ROBOT_PROTOCOL_JSON="${CMAKE_BINARY_DIR}/robot-protocol.json")
  add_dependencies(${name} asr-server)
  catch_discover_tests(${name} TEST_PREFIX "${prefix}: " EXTRA_ARGS -w NoTests
    PROPERTIES TIMEOUT 900)
endfunction()

asr_http_test_binary(integration_http integration
  integration/test_system.cpp
  integration/test_catalog.cpp
  integration/test_import.cpp
  integration/test_bad_input.cpp
  integration/test_recognition.cpp
  integration/test_prediction.cpp
  integration/test_jobs.cpp
  integration/test_nbv.cpp
  integration/test_sessions.cpp
  integration/test_cli.cpp
  integration/test_robots.cpp
  integration/test_conventions.cpp
  integration/test_streaming.cpp
  integration/test_reliability.cpp
  integration/test_auth.cpp
  integration/test_fleet.cpp
  support/robot_support.cpp
  support/stream_client.cpp
  support/test_database.cpp
)

# Engine components on the real asr-ros data (loaded through storage).
add_executable(component_recognition
  support/temp_dir.cpp
  support/real_data.cpp
  component/test_recognition_real.cpp
  component/test_prediction_real.cpp
  component/test_sim_real.cpp
  component/test_session_real.cpp
  component/test_session_matrix.cpp
)
target_link_libraries(component_recognition PRIVATE asr_catch_main asr_storage asr_robot_adapters
  asr_session_matrix)
target_compile_definitions(component_recognition PRIVATE ${ASR_TEST_DEFINES})
catch_discover_tests(component_recognition TEST_PREFIX "component: " EXTRA_ARGS -w NoTests)

add_executable(unit_robot_adapters
  unit/robot_adapters/test_sim_robot.cpp
  unit/robot_adapters/test_protocol.cpp
)
target_link_libraries(unit_robot_adapters PRIVATE asr_catch_main asr_robot_adapters)
catch_discover_tests(unit_robot_adapters TEST_PREFIX "unit_robot_adapters: " EXTRA_ARGS -w NoTests)

# Checks of the repository itself (self-contained, licenses beside the data).
add_executable(repository_checks
  repository/test_self_contained.cpp
  repository/test_layering.cpp
  repository/test_function_length.cpp
)
target_link_libraries(repository_checks PRIVATE asr_catch_main)
target_compile_definitions(repository_checks PRIVATE ${ASR_TEST_DEFINES})
catch_discover_tests(repository_checks TEST_PREFIX "repository: " EXTRA_ARGS -w NoTests)
add_test(NAME "repository: make run builds the server and its viewer, not the tests"
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/repository/make_run_builds_the_server.sh ${CMAKE_SOURCE_DIR})

# The ROS 1 bridge (clients/ros1/asr_ros, built in a fresh workspace): roscore on loopback, its
# sim_mild node acting on an `asr-server sim-robot`, the bridge and the server, a short session. Debian's
# python3 (the one that sees python3-rospy) runs it.
add_test(NAME "ros1: a session through the http adapter, the ROS 1 bridge and ROS stand-in nodes"
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/ros1/test_ros1_bridge.py
          --server $<TARGET_FILE:asr-server> --data ${ASR_DATA_DIR} --source ${CMAKE_SOURCE_DIR})
set_tests_properties("ros1: a session through the http adapter, the ROS 1 bridge and ROS stand-in nodes"
  PROPERTIES TIMEOUT 600)

# The asr_ros catkin package (clients/ros1/asr_ros) built in a fresh workspace; demo.launch with a
# SearchScenes goal, its feedback and cancel, the session monitor's events and markers, bags.
add_test(NAME "ros1: the asr_ros package builds, and demo.launch serves the SearchScenes action, markers and bags"
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/ros1/test_ros1_package.py
          --server $<TARGET_FILE:asr-server> --source ${CMAKE_SOURCE_DIR})
set_tests_properties("ros1: the asr_ros package builds, and demo.launch serves the SearchScenes action, markers and bags"
  PROPERTIES TIMEOUT 900)

# The Python client (clients/python) and asrctl against a live server on the demo data.
add_test(NAME "python client and asrctl against a live server on the demo data"
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/clients/python/tests/run_against_server.py
          --server $<TARGET_FILE:asr-server> --manifest ${CMAKE_SOURCE_DIR}/data/demo-data.txt)
set_tests_properties("python client and asrctl against a live server on the demo data"
  PROPERTIES TIMEOUT 900)

# An independent contract check: the pinned Prism proxy in front of a live server, replaying the
# README walkthrough, the Python client's tests and error cases (make spec installs Prism).
add_test(NAME "contract: Prism's validating proxy finds no answer the spec does not allow"
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/contract/prism_check.py
          --server $<TARGET_FILE:asr-server> --source ${CMAKE_SOURCE_DIR})
set_tests_properties("contract: Prism's validating proxy finds no answer the spec does not allow"
  PROPERTIES TIMEOUT 900)

# The web viewer (clients/web): its event reducer under node's test runner, and the page end to
# end in Debian's Chromium (playwright-core, installed by `make build` with npm ci in clients/web)
# following a simulated session on a live server. Screenshots go to the build directory.
add_test(NAME "web: the viewer's event reducer (node --test)"
  COMMAND node --test ${CMAKE_SOURCE_DIR}/clients/web/tests/
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/clients/web)
add_test(NAME "web: the viewer in Chromium follows a live session, replays it, draws it in 2D and 3D"
  COMMAND node ${CMAKE_SOURCE_DIR}/clients/web/tests/viewer_e2e.mjs
          --server $<TARGET_FILE:asr-server> --manifest ${CMAKE_SOURCE_DIR}/data/demo-data.txt
          --out ${CMAKE_BINARY_DIR}/screenshots
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/clients/web)
set_tests_properties("web: the viewer in Chromium follows a live session, replays it, draws it in 2D and 3D"
  PROPERTIES TIMEOUT 600)

# Fuzzing (tests/fuzz): the libFuzzer targets built with clang and run on 10000 inputs each with
# a fixed seed, alone (the build is heavy). `make fuzz` runs them for minutes.
add_test(NAME "fuzz: the JSON endpoints, asr-ros importers and map reader, 10000 inputs each"
  COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/fuzz.sh)
set_tests_properties("fuzz: the JSON endpoints, asr-ros importers and map reader, 10000 inputs each"
  PROPERTIES TIMEOUT 2400 RUN_SERIAL TRUE
  ENVIRONMENT "FUZZ_BUILD_DIR=${CMAKE_BINARY_DIR}/fuzz;FUZZ_RUNS=10000")

# The crash test (tests/crash): 20 SIGKILLs at seeded random points during imports, learning and
# session runs; after each, integrity_check, every acknowledged write, no partial import.
add_test(NAME "crash: 20 kills during imports, learning and sessions lose no acknowledged write"
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/crash/crash_test.py
          --server $<TARGET_FILE:asr-server> --data ${ASR_DATA_DIR} --rounds 20 --seed 1)
set_tests_properties("crash: 20 kills during imports, learning and sessions lose no acknowledged write"
  PROPERTIES TIMEOUT 1200)

# Hostile clients (tests/reliability): the cases an adversarial probe broke, over real HTTP on
# loopback at a scale of thousands, each bounded in time.
asr_http_test_binary(reliability reliability
  reliability/hostile_support.cpp
  reliability/test_streams_and_sessions.cpp
  reliability/test_limits.cpp
)
