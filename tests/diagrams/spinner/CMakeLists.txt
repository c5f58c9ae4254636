# tests/diagrams/spinner: the flight stack in closed loop with the plant, also with a plant that
# is not its model, and the de-spun LiDAR.
spinner_test(NAME spinner_assemblies_test
  SOURCES flight_stack_test.cc model_mismatch_test.cc simulated_vehicle_test.cc despun_lidar_test.cc
  DEPS spinner_diagrams_spinner spinner_simulator spinner_physics spinner_systems_primitives
       spinner_examples_support spinner_study spinner_vehicle
       spinner_deps_sundials_simbody)
