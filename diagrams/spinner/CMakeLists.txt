# diagrams/spinner: the SPINNER assemblies -- the flight stack (with its LIO), the simulated
# vehicle, and the hardware vehicle.
spinner_library(NAME spinner_diagrams_spinner EXPORT_NAME assemblies
  SOURCES flight_stack.cc simulated_vehicle.cc hardware_vehicle.cc
  DEPS spinner_diagrams spinner_systems_controllers spinner_systems_planning spinner_physics
       spinner_systems_primitives
       spinner_systems_sensors spinner_systems_estimators spinner_systems_mapping spinner_systems_hardware
       spinner_vehicle)
