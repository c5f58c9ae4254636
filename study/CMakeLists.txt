# study/: the machinery every study executable shares -- the typed YAML configuration with
# --set overlays and suggestions, the command line (StudyOptions, RunStudy), results.json,
# CSV time series, the progress bar and order statistics. yaml-cpp is private (config.cc only);
# nlohmann/json_fwd.hpp appears in results.h.
spinner_library(NAME spinner_study
  SOURCES archive.cc config.cc config_node.cc suggest.cc results.cc csv_writer.cc progress_bar.cc
          study_options.cc statistics.cc csv_table.cc
  DEPS nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp)
