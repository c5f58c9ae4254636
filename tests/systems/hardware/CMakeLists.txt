# tests/systems/hardware: the MAVLink 2 codec (issue 8), one binary.
spinner_test(NAME hardware_test
  SOURCES mavlink_test.cc
  DEPS spinner_systems_hardware)
