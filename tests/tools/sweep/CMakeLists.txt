# spinner-sweep's command line, its kill-and-resume, and MPI against local runs.
spinner_test(NAME tools_sweep_test SOURCES spinner_sweep_test.cc DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(tools_sweep_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                                                    SWEEP_FAKE_STUDY="$<TARGET_FILE:sweep_fake_study>")
add_dependencies(tools_sweep_test spinner-sweep sweep_fake_study spinner-track)
