# tests/viewer: the live stream's WebSocket server and LiveStream, against an independent test
# client (ws_test_client.h) on loopback. live_stream_test counts allocations
# (tests/test_utilities/allocation_counter.cc interposes malloc for the whole binary).
spinner_test(NAME viewer_live_test
  SOURCES websocket_handshake_test.cc websocket_server_test.cc live_stream_test.cc
          ${PROJECT_SOURCE_DIR}/tests/test_utilities/allocation_counter.cc
  DEPS spinner_viewer)
