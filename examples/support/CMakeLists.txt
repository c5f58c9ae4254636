# examples/support: what is specific to the studies -- the integrator study's problems, step-response
# metrics, the SPINNER hover diagram (spinner_hover.h), the flight configuration the flying studies
# share (flight_config.h), the ranges of their keys (spinner_config.h), a simulated flight and what
# it records (simulated_flight.h), the scene clearance judge and the forest route.
spinner_library(NAME spinner_examples_support INTERNAL
  SOURCES
    flight_config.cc
    spinner_config.cc
    simulated_flight.cc
    recovery.cc
    mission.cc
    plate_fit.cc
    spin_up.cc
    step_response.cc
    integration_problem.cc
    integration_problems.cc
    integrator_sweep.cc
    spinner_hover.cc
    scene_clearance.cc
    forest_route.cc
    grid_planner.cc
    sphere_grid.cc
    fov_metrics.cc
    fov_runs.cc
    fcu_frame_loop.cc
    hardware_log.cc
  DEPS spinner_study nlohmann_json::nlohmann_json spinner_simulator spinner_diagrams spinner_physics
       spinner_systems_primitives spinner_systems_sensors spinner_systems_controllers spinner_systems_planning
       spinner_diagrams_spinner spinner_realtime spinner_systems_hardware spinner_systems_framework
       spinner_systems_estimators spinner_vehicle)
