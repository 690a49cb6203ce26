cmake_minimum_required(VERSION 3.20)
project(asr_server VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(ASR_WERROR "Treat warnings as errors" ON)
option(ASR_BUILD_TESTS "Build the tests" ON)
# libFuzzer targets (tests/fuzz; clang only; scripts/fuzz.sh builds and runs them): everything is
# built with ASan, UBSan and libFuzzer's coverage instrumentation.
option(ASR_FUZZ "Build the libFuzzer targets" OFF)
if(ASR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ASR_FUZZ needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra)
if(ASR_WERROR)
  add_compile_options(-Werror)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PostgreSQL REQUIRED)
find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(pugixml REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(CLI11 REQUIRED)

# ---- engine: algorithms and domain types (Eigen only) ----
add_library(asr_engine STATIC
  engine/geometry/pose.cpp
  engine/scene/observation.cpp
  engine/scene/object_type.cpp
  engine/scene/environment.cpp
  engine/ism/ism_model.cpp
  engine/ism/vote_math.cpp
  engine/ism/recognizer.cpp
  engine/ism/tracks.cpp
  engine/ism/trainer.cpp
  engine/ism/orientation_stability.cpp
  engine/prediction/pose_predictor.cpp
  engine/prediction/scene_sampler.cpp
  engine/robot/robot_model.cpp
  engine/scene/cost_grid.cpp
  engine/common/executor.cpp
  engine/nbv/candidates.cpp
  engine/nbv/orientation_table.cpp
  engine/nbv/view_rating.cpp
  engine/nbv/planner.cpp
  engine/search/world_model.cpp
  engine/search/coverage_search.cpp
  engine/search/asr_session.cpp
  engine/topology/topology.cpp
  engine/topology/cost.cpp
  engine/topology/search.cpp
  engine/topology/combinatorial_trainer.cpp
)
target_include_directories(asr_engine PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(asr_engine PUBLIC Eigen3::Eigen Threads::Threads)

# ---- storage: the schema on SQLite or PostgreSQL, repositories, importers ----
add_library(asr_storage STATIC
  storage/connection.cpp
  storage/sqlite.cpp
  storage/postgres.cpp
  storage/database.cpp
  storage/object_type_store.cpp
  storage/scene_store.cpp
  storage/model_store.cpp
  storage/environment_store.cpp
  storage/session_store.cpp
  storage/job_store.cpp
  storage/lease_store.cpp
  storage/idempotency_store.cpp
  storage/import/xml_reader.cpp
  storage/import/text_numbers.cpp
  storage/import/asr_ros_db.cpp
  storage/import/object_metadata.cpp
  storage/import/world_xml.cpp
  storage/import/ros_map.cpp
  storage/import/import_path.cpp
  storage/import/seed.cpp
)
target_link_libraries(asr_storage PUBLIC asr_engine PRIVATE SQLite::SQLite3 PostgreSQL::PostgreSQL yaml-cpp
                      pugixml::pugixml)

# ---- codec: typed JSON fields and the geometry both the API and the robot protocol write ----
add_library(asr_codec STATIC
  codec/json_fields.cpp
  codec/geometry_json.cpp
  codec/did_you_mean.cpp
  codec/timestamp.cpp
)
target_link_libraries(asr_codec PUBLIC asr_engine nlohmann_json::nlohmann_json)

# ---- robot adapters: implementations of the engine's robot port ----
add_library(asr_robot_adapters STATIC
  robot_adapters/protocol/robot_protocol.cpp
  robot_adapters/sim/sim_robot.cpp
  robot_adapters/sim/sensing.cpp
  robot_adapters/http/http_transport.cpp
  robot_adapters/http/http_robot.cpp
  robot_adapters/external/external_robot.cpp
  robot_adapters/recording_port.cpp
  robot_adapters/adapter_factory.cpp
)
target_link_libraries(asr_robot_adapters PUBLIC asr_engine asr_codec
  PRIVATE Boost::boost Threads::Threads)
target_compile_definitions(asr_robot_adapters PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)

# ---- server: HTTP, JSON, problem+json, metrics ----
# The spec is embedded in the binary so that GET /v1/openapi.yaml serves exactly the contract
# it was built with.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/api_spec/openapi.yaml
  ${CMAKE_SOURCE_DIR}/api_spec/robot-protocol.yaml)
file(READ ${CMAKE_SOURCE_DIR}/api_spec/openapi.yaml ASR_OPENAPI_YAML)
file(READ ${CMAKE_SOURCE_DIR}/api_spec/robot-protocol.yaml ASR_ROBOT_PROTOCOL_YAML)
configure_file(server/api/openapi_spec.cpp.in ${CMAKE_BINARY_DIR}/generated/openapi_spec.cpp @ONLY)
# server/http: the generic HTTP transport (server, router, problems, conventions, auth, metrics,
# static files, JSON bodies); it knows no resource of the API.
add_library(asr_http STATIC
  server/http/http_server.cpp
  server/http/router.cpp
  server/http/json_io.cpp
  server/http/problem.cpp
  server/http/metrics.cpp
  server/http/static_files.cpp
  server/http/digest.cpp
  server/http/auth.cpp
  server/http/http_conventions.cpp
  server/http/pagination.cpp
  server/http/query.cpp
)
target_link_libraries(asr_http
  PUBLIC asr_engine asr_codec Boost::boost nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE OpenSSL::Crypto)
target_compile_definitions(asr_http PUBLIC BOOST_BEAST_USE_STD_STRING_VIEW)

# server/service (sessions, jobs, caches), server/api (the resources: thin handlers and their
# codecs), server/sim (asr-server sim-robot), server/cli (the command line).
add_library(asr_server_lib STATIC
  server/service/compute_service.cpp
  server/service/cost_grid_cache.cpp
  server/service/recognizer_cache.cpp
  server/service/session_executor.cpp
  server/service/session_manager.cpp
  server/service/leases.cpp
  server/service/session_fleet.cpp
  server/service/session_types.cpp
  server/service/job_manager.cpp
  server/service/sim_world.cpp
  server/service/references.cpp
  server/service/event_text_cache.cpp
  server/api/app.cpp
  server/api/codecs.cpp
  server/api/codecs_ism.cpp
  server/api/session_codec.cpp
  server/api/session_record.cpp
  server/api/event_stream.cpp
  server/api/handlers_system.cpp
  server/api/handlers_catalog.cpp
  server/api/handlers_import.cpp
  server/api/handlers_ism.cpp
  server/api/handlers_nbv.cpp
  server/api/handlers_sessions.cpp
  server/api/handlers_jobs.cpp
  server/sim/sim_robot_service.cpp
  server/cli/config.cpp
  server/cli/cli.cpp
  ${CMAKE_BINARY_DIR}/generated/openapi_spec.cpp
)
target_link_libraries(asr_server_lib
  PUBLIC asr_http asr_engine asr_storage asr_robot_adapters
  PRIVATE CLI11::CLI11)

add_executable(asr-server server/cli/main.cpp)
target_link_libraries(asr-server PRIVATE asr_server_lib)

# The web viewer beside the binary (bin/web), served at /ui.
add_custom_target(web_assets ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR}/clients/web -DDST=${CMAKE_BINARY_DIR}/bin/web
          -P ${CMAKE_SOURCE_DIR}/clients/web/copy_assets.cmake
  COMMENT "Copying the web viewer to bin/web")

# The session scenarios of the bundled worlds, shared by the benchmark and the component test.
add_library(asr_session_matrix STATIC tests/support/session_matrix.cpp)
target_link_libraries(asr_session_matrix PUBLIC asr_storage asr_robot_adapters)

if(ASR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Benchmarks (make bench): tables on stdout, never asserted in tests.
add_executable(bench_recognition bench/bench_recognition.cpp)
target_link_libraries(bench_recognition PRIVATE asr_storage)
add_executable(bench_prediction bench/bench_prediction.cpp)
target_link_libraries(bench_prediction PRIVATE asr_storage)
add_executable(bench_nbv bench/bench_nbv.cpp)
target_link_libraries(bench_nbv PRIVATE asr_storage)
add_executable(bench_sessions bench/bench_sessions.cpp)
target_link_libraries(bench_sessions PRIVATE asr_storage asr_robot_adapters)
add_executable(bench_session_matrix bench/bench_session_matrix.cpp)
target_link_libraries(bench_session_matrix PRIVATE asr_session_matrix)
add_executable(bench_topology bench/bench_topology.cpp)
target_link_libraries(bench_topology PRIVATE asr_storage)
add_executable(bench_prediction_accuracy bench/bench_prediction_accuracy.cpp)
target_link_libraries(bench_prediction_accuracy PRIVATE asr_storage)

if(ASR_FUZZ)
  foreach(target fuzz_http_json fuzz_world_xml fuzz_ros_map fuzz_asr_ros_sqlite fuzz_robot_protocol
                 fuzz_session_codec)
    add_executable(${target} tests/fuzz/${target}.cpp)
    target_link_libraries(${target} PRIVATE asr_server_lib)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
