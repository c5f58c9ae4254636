# examples/support: what is specific to the studies -- the SPINNER hover diagram (spinner_hover.h),
# the flight configuration the flying studies share (flight_config.h) and the ranges of their keys
# (spinner_config.h), a simulated flight and what it records (simulated_flight.h); per study: the
# integrator study's problems and sweep, step-response metrics, the plate fit and spin-up, the
# gust's recovery, the mission's world (its scene as a config section, mission_scene.h) and
# outcome with the scene clearance judge, the onboard map's coverage and the forest route, the
# FoV runs and metrics, the hardware flight's inner loop and log.
spinner_library(NAME spinner_examples_support INTERNAL
  SOURCES
    flight_config.cc
    spinner_config.cc
    simulated_flight.cc
    stack_replay.cc
    replay_tap.cc
    recovery.cc
    mission.cc
    mission_scene.cc
    campaign.cc
    plate_fit.cc
    spin_up.cc
    step_response.cc
    integration_problem.cc
    integration_problems.cc
    integrator_sweep.cc
    spinner_hover.cc
    scene_clearance.cc
    map_coverage.cc
    forest_route.cc
    grid_planner.cc
    sphere_grid.cc
    fov_metrics.cc
    fov_runs.cc
    fcu_frame_loop.cc
    hardware_log.cc
    execution_results.cc
  DEPS spinner_study spinner_sweep nlohmann_json::nlohmann_json spinner_simulator spinner_diagrams spinner_physics
       spinner_systems_primitives spinner_systems_sensors spinner_systems_controllers spinner_systems_planning
       spinner_diagrams_spinner spinner_realtime spinner_systems_hardware spinner_systems_framework
       spinner_systems_estimators spinner_systems_mapping spinner_vehicle spinner_viewer)
