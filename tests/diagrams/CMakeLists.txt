spinner_test(NAME diagrams_test SOURCES diagram_builder_test.cc diagram_test.cc
  DEPS spinner_diagrams spinner_simulator)
# The event engine the Simulator and the RealtimeExecutor share.
spinner_test(NAME event_engine_test SOURCES event_engine_test.cc DEPS spinner_diagrams)
