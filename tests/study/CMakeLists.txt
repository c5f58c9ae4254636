# tests/study
spinner_test(NAME study_test
  SOURCES archive_test.cc config_test.cc csv_writer_test.cc csv_table_test.cc statistics_test.cc
          progress_bar_test.cc
          results_test.cc study_options_test.cc suggest_test.cc
  DEPS spinner_study nlohmann_json::nlohmann_json)
