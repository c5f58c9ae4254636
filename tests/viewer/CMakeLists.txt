# tests/viewer: the live stream's WebSocket server and LiveStream, against an independent test
# client (ws_test_client.h) on loopback. live_stream_test counts allocations
# (tests/test_utilities/allocation_counter.cc interposes malloc for the whole binary).
spinner_test(NAME viewer_live_test
  SOURCES websocket_handshake_test.cc websocket_server_test.cc live_stream_test.cc live_stream_config_test.cc
          ${PROJECT_SOURCE_DIR}/tests/test_utilities/allocation_counter.cc
  DEPS spinner_viewer)

# Interop: Node's built-in WebSocket client (Node 20, --experimental-websocket; no npm package)
# reads the live stream. Without node this test fails: it is not optional.
find_program(SPINNER_VIEWER_NODE_EXECUTABLE node)
if(NOT SPINNER_VIEWER_NODE_EXECUTABLE)
  message(WARNING "node not found: viewer_node_test will fail (scripts/run installs it)")
  set(SPINNER_VIEWER_NODE_EXECUTABLE node)
endif()
spinner_test(NAME viewer_node_test SOURCES node_websocket_client_test.cc
  DEPS spinner_viewer nlohmann_json::nlohmann_json)
target_compile_definitions(viewer_node_test PRIVATE
  SPINNER_NODE_EXECUTABLE="${SPINNER_VIEWER_NODE_EXECUTABLE}"
  SPINNER_NODE_CLIENT_JS="${CMAKE_CURRENT_SOURCE_DIR}/node_client.js")

# The replay's records, manifest, writer and recorder.
spinner_test(NAME viewer_test
  SOURCES replay_records_test.cc replay_writer_test.cc replay_recorder_test.cc
  DEPS spinner_viewer nlohmann_json::nlohmann_json)
