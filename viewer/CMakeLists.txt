# viewer/: what the browser viewer (tools/viewer/) shows -- the replay's layers and the sink
# records go to (record_sink.h), the records and their encoding (replay_records.h), the
# manifest (replay_manifest.h), the replay folder's writer (replay_writer.h) and the recorder
# that encodes a flight's records at their rates for a list of sinks (replay_recorder.h).
# docs/replay.md is the format.
spinner_library(NAME spinner_viewer
  SOURCES record_sink.cc replay_records.cc replay_manifest.cc replay_writer.cc replay_recorder.cc
  DEPS Eigen3::Eigen Threads::Threads PRIVATE_DEPS nlohmann_json::nlohmann_json)
