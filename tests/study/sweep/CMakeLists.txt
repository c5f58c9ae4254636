# tests/study/sweep: the sweep file, the runner (over sweep_fake_study, a study with closed-form
# figures) and the tables.
add_executable(sweep_fake_study fake_study.cc)
spinner_apply_flags(sweep_fake_study)
target_link_libraries(sweep_fake_study PRIVATE spinner_study)
set_target_properties(sweep_fake_study PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
spinner_test(NAME study_sweep_test
  SOURCES sweep_spec_test.cc sweep_runner_test.cc sweep_tables_test.cc
  DEPS spinner_sweep nlohmann_json::nlohmann_json)
target_compile_definitions(study_sweep_test PRIVATE SWEEP_FAKE_STUDY="$<TARGET_FILE:sweep_fake_study>")
add_dependencies(study_sweep_test sweep_fake_study)
