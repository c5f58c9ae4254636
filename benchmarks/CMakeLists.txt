# Google Benchmark programs (not run by ctest; see the README).
spinner_executable(NAME bench_framework SOURCES bench_framework.cc
  DEPS spinner_simulator spinner_diagrams spinner_systems_primitives benchmark::benchmark)
spinner_executable(NAME bench_spinner_plant SOURCES bench_spinner_plant.cc
  DEPS spinner_physics spinner_simulator spinner_examples_support spinner_deps_sundials_simbody
       benchmark::benchmark)
# The Lidar block against the bare Embree loop over the same rays.
spinner_executable(NAME bench_lidar SOURCES bench_lidar.cc
  DEPS spinner_systems_sensors spinner_systems_primitives spinner_simulator spinner_diagrams embree)
# MINCO minimum-jerk and minimum-snap solve time per piece.
spinner_executable(NAME bench_minco SOURCES bench_minco.cc
  DEPS spinner_optimization benchmark::benchmark)
# NMPC solve time at N = 20 in the closed-loop lemniscate, Gauss-Newton and exact Hessian.
spinner_executable(NAME bench_nmpc SOURCES bench_nmpc.cc
  DEPS spinner_diagrams_spinner spinner_simulator spinner_physics spinner_systems_primitives
       spinner_vehicle spinner_examples_support spinner_deps_sundials_simbody benchmark::benchmark)
# RealtimeExecutor jitter at 400 Hz, idle and loaded (a plain main, not Google Benchmark).
spinner_executable(NAME bench_realtime SOURCES bench_realtime.cc
  DEPS spinner_realtime spinner_diagrams)
# VoxelMap k-NN and frame insertion on a synthetic garage, and FitPlane.
spinner_executable(NAME bench_voxel_map SOURCES bench_voxel_map.cc
  DEPS spinner_systems_estimators benchmark::benchmark)
# LIO time per 20,000-point frame, spinning at 9.3 rad/s in the garage.
spinner_executable(NAME bench_lio SOURCES bench_lio.cc
  DEPS spinner_examples_support spinner_systems_estimators spinner_systems_sensors spinner_systems_primitives spinner_simulator
       spinner_diagrams spinner_physics benchmark::benchmark)
# End-to-end latency, IMU frame in -> rotor command out, over UDP on loopback; --live: with a
# LiveStream fed from the loop, without and with a reading client.
spinner_executable(NAME bench_fcu_latency SOURCES bench_fcu_latency.cc
  DEPS spinner_realtime spinner_systems_hardware spinner_systems_primitives spinner_diagrams
       spinner_examples_support spinner_viewer)
# spinner-sweep's cost per case against a bare fork/exec/wait of the same process.
spinner_executable(NAME bench_sweep SOURCES bench_sweep.cc DEPS spinner_sweep benchmark::benchmark)
# OccupancyMap: a 20,000-point spinning frame into the 0.2 m rolling window; its queries.
spinner_executable(NAME bench_occupancy_map SOURCES bench_occupancy_map.cc
  DEPS spinner_systems_mapping benchmark::benchmark)
# The receding-horizon planner: one replan (A* + MINCO back end) in a mapped forest.
spinner_executable(NAME bench_local_planner SOURCES bench_local_planner.cc
  DEPS spinner_systems_planning spinner_systems_mapping benchmark::benchmark)
# LiveStream::Write() per record (pose, 2000-point frame) with 0, 1 and 2 reading clients.
spinner_executable(NAME bench_live_stream SOURCES bench_live_stream.cc
  DEPS spinner_viewer benchmark::benchmark)
