# tests/diagrams/simulator

# The step loop.
spinner_test(NAME simulator_test SOURCES simulator_test.cc DEPS spinner_simulator spinner_diagrams)
spinner_test(NAME simulator_limit_malloc_test SOURCES simulator_limit_malloc_test.cc
  DEPS spinner_simulator spinner_diagrams)

# SUNDIALS integrators.
spinner_test(NAME sundials_integrators_test SOURCES sundials_integrators_test.cc
  DEPS spinner_simulator spinner_diagrams GTest::gmock)

# CVODE and Simbody's CPodes in one binary: guards the link order of
# spinner_deps_sundials_simbody. Links nothing else on purpose.
spinner_test(NAME link_clash_test SOURCES link_clash_test.cc
  DEPS spinner_simulator spinner_deps_sundials_simbody)
spinner_sources_include_simbody(link_clash_test.cc)

# Witness functions and the restart policy.
spinner_test(NAME witness_test SOURCES witness_test.cc DEPS spinner_simulator spinner_diagrams)
