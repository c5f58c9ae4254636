spinner_library(NAME spinner_simulator
  SOURCES integrator.cc fixed_step_integrator.cc explicit_euler_integrator.cc
          runge_kutta4_integrator.cc simulator.cc
          sundials_integrator.cc cvode_integrator.cc arkode_integrator.cc integrator_factory.cc
  DEPS spinner_diagrams spinner_systems_framework
  PRIVATE_DEPS spinner_deps_sundials_simbody)
