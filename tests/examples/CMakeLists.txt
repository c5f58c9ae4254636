add_subdirectory(support)
spinner_test(NAME examples_test SOURCES oscillator_test.cc DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(examples_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(examples_test spinner-oscillator)
spinner_test(NAME examples_integrators_test SOURCES integrators_test.cc
  DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(examples_integrators_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(examples_integrators_test spinner-integrators)
spinner_test(NAME examples_plates_test SOURCES plates_test.cc DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(examples_plates_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(examples_plates_test spinner-plates)
# spinner-fov, a short run.
spinner_test(NAME examples_fov_test SOURCES fov_test.cc DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(examples_fov_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(examples_fov_test spinner-fov)
# spinner-gust, a short run.
spinner_test(NAME examples_gust_test SOURCES gust_test.cc DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(examples_gust_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(examples_gust_test spinner-gust)
# spinner-track, one lap: the tracking regression guard.
spinner_test(NAME examples_track_test SOURCES track_test.cc DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(examples_track_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(examples_track_test spinner-track)
# spinner-navigate, a short garage segment on the LIO: the estimator-in-the-loop guard.
spinner_test(NAME examples_navigate_test SOURCES navigate_test.cc DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(examples_navigate_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(examples_navigate_test spinner-navigate)
# spinner-fcu-emulator, flown by a scripted flyer over UDP on loopback.
spinner_test(NAME examples_fcu_emulator_test RUN_SERIAL SOURCES fcu_emulator_test.cc
  DEPS nlohmann_json::nlohmann_json spinner_systems_hardware spinner_examples_support spinner_physics
       spinner_deps_sundials_simbody)
target_compile_definitions(examples_fcu_emulator_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(examples_fcu_emulator_test spinner-fcu-emulator)
# Hardware in the loop: spinner-fly against spinner-fcu-emulator on loopback, in real
# time -- RUN_SERIAL, so that no other test takes the cores the two processes need.
spinner_test(NAME examples_fly_test RUN_SERIAL SOURCES fly_test.cc
  DEPS nlohmann_json::nlohmann_json spinner_systems_hardware spinner_viewer)
target_compile_definitions(examples_fly_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(examples_fly_test spinner-fly spinner-fcu-emulator spinner-gust)
# Bad input to every study: exit status 2, one line naming the key and where it came from.
spinner_test(NAME examples_config_errors_test SOURCES config_errors_test.cc)
target_compile_definitions(examples_config_errors_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(examples_config_errors_test spinner-oscillator spinner-integrators spinner-plates spinner-fov
  spinner-gust spinner-track spinner-navigate spinner-fly spinner-fcu-emulator)
# Install, then build and run examples/downstream against the installed package.
add_test(NAME examples_downstream_install_and_build
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/downstream_work -DGENERATOR=${CMAKE_GENERATOR}
          -DCXX=${CMAKE_CXX_COMPILER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/downstream_test.cmake)
set_tests_properties(examples_downstream_install_and_build PROPERTIES TIMEOUT 600)
# A study's replay/ read back against its truth (spinner-navigate, a short forest mission).
spinner_test(NAME examples_replay_test SOURCES replay_test.cc
  DEPS nlohmann_json::nlohmann_json spinner_examples_support spinner_viewer spinner_study spinner_physics
       spinner_deps_sundials_simbody)
target_compile_definitions(examples_replay_test PRIVATE SPINNER_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(examples_replay_test spinner-navigate)
