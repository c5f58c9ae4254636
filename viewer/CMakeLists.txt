# viewer: the replay's record sinks (docs/replay.md): the layers, the live WebSocket stream and
# its config key (viewer.live_port, with spinner_study's Config).
# SHA-1 for the WebSocket handshake from OpenSSL's libcrypto (private); the manifest's check
# with nlohmann_json (private).
spinner_library(NAME spinner_viewer
  SOURCES record_sink.cc websocket_handshake.cc websocket_frame.cc websocket_connection.cc websocket_server.cc live_stream.cc live_stream_config.cc
  DEPS spinner_study Threads::Threads
  PRIVATE_DEPS OpenSSL::Crypto nlohmann_json::nlohmann_json)
