# tests/physics
spinner_test(NAME physics_test
  SOURCES simbody_plant_test.cc simbody_native_run_test.cc simbody_hook_test.cc
  DEPS spinner_physics spinner_simulator spinner_diagrams spinner_systems_primitives
       spinner_deps_sundials_simbody)
spinner_sources_include_simbody(simbody_hook_test.cc)

# The SPINNER vehicle: plant, parameters, wind.
spinner_test(NAME spinner_plant_test
  SOURCES spinner_plant_test.cc wind_field_test.cc
  DEPS spinner_physics spinner_simulator spinner_examples_support spinner_diagrams
       spinner_systems_primitives spinner_vehicle spinner_deps_sundials_simbody)

# Scenes and the Embree ray caster.
spinner_test(NAME scene_test SOURCES scene_test.cc scene_generators_test.cc DEPS spinner_physics)
