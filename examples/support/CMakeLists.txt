# examples/support: what every study executable shares -- command line, configuration,
# results.json, CSV time series, progress display, step-response metrics, the integrator
# study's problems, the SPINNER hover diagram (spinner_hover.h), the flight stack's shared
# configuration (flight_config.h) and order statistics (statistics.h).
# yaml-cpp is private (config.cc only); nlohmann/json_fwd.hpp appears in results.h.
spinner_library(NAME spinner_examples_support
  SOURCES
    config.cc
    config_node.cc
    flight_config.cc
    statistics.cc
    csv_writer.cc
    progress_bar.cc
    results.cc
    step_response.cc
    study_options.cc
    suggest.cc
    integration_problem.cc
    spinner_hover.cc
    scene_clearance.cc
    forest_route.cc
  DEPS nlohmann_json::nlohmann_json spinner_simulator spinner_physics spinner_systems_primitives
       spinner_systems_controllers spinner_diagrams_spinner
  PRIVATE_DEPS yaml-cpp)
