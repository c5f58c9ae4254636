# tests/examples/support
spinner_test(NAME examples_support_test
  SOURCES
    config_test.cc
    csv_writer_test.cc
    flight_config_test.cc
    plot_study_test.cc
    statistics_test.cc
    progress_bar_test.cc
    results_test.cc
    step_response_test.cc
    study_options_test.cc
    suggest_test.cc
    scene_clearance_test.cc
    forest_route_test.cc
  DEPS spinner_examples_support nlohmann_json::nlohmann_json)
