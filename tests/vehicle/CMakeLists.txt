# tests/vehicle: the body-state layout and the vehicle model (Eq. 5 against r x F).
spinner_test(NAME vehicle_test SOURCES body_state_test.cc vehicle_model_test.cc
  DEPS spinner_vehicle)
