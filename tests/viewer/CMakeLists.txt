# tests/viewer: the replay's records, manifest, writer and recorder, one binary.
spinner_test(NAME viewer_test
  SOURCES replay_records_test.cc replay_writer_test.cc replay_recorder_test.cc
  DEPS spinner_viewer nlohmann_json::nlohmann_json)
