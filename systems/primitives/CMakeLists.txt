# systems/primitives: the basic blocks (sources, gains, sums, integrators,
# holds, limits, routing, logging).
spinner_library(NAME spinner_systems_primitives
  SOURCES argument_check.cc constant.cc gain.cc adder.cc integrator_block.cc pass_through.cc
          zero_order_hold.cc saturation.cc mux.cc demux.cc vector_log.cc prescribed_spin.cc
  DEPS spinner_systems_framework)
