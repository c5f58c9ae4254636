# study/sweep/: spinner-sweep's machinery -- the sweep file and its cases, one process per case,
# the coordinator and worker loops (MPI stays in tools/sweep, behind WorkerLink and
# CoordinatorLink), and the tables gathered from the case folders.
spinner_library(NAME spinner_sweep
  SOURCES sweep_spec.cc case_process.cc case_outcome.cc sweep_runner.cc sweep_tables.cc
  DEPS spinner_study
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json)
