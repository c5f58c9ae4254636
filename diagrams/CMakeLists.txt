spinner_library(NAME spinner_diagrams
  SOURCES diagram.cc diagram_builder.cc event_engine.cc
  DEPS spinner_systems_framework)
