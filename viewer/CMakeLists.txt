# viewer/: what the browser viewer (tools/viewer/) shows (docs/replay.md is the format) -- the
# replay's layers and the sink records go to (record_sink.h), the records and their encoding
# (replay_records.h), the manifest (replay_manifest.h), the replay folder's writer
# (replay_writer.h), the recorder that encodes a flight's records at their rates for a list of
# sinks (replay_recorder.h), and the live WebSocket stream with its config key
# (viewer.live_port, with spinner_study's Config).
# SHA-1 for the WebSocket handshake from OpenSSL's libcrypto (private); the manifest with
# nlohmann_json (private).
spinner_library(NAME spinner_viewer
  SOURCES record_sink.cc replay_records.cc replay_manifest.cc replay_writer.cc replay_recorder.cc
          websocket_handshake.cc websocket_frame.cc websocket_connection.cc websocket_server.cc live_stream.cc
          live_stream_config.cc
  DEPS spinner_study Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS OpenSSL::Crypto nlohmann_json::nlohmann_json)
