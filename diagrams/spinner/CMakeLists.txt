# diagrams/spinner: the SPINNER assemblies (issue 6: the flight stack).
spinner_library(NAME spinner_diagrams_spinner
  SOURCES flight_stack.cc simulated_vehicle.cc
  DEPS spinner_diagrams spinner_systems_controllers spinner_systems_planning spinner_physics
       spinner_systems_primitives
       spinner_systems_sensors)
