# spinner-sweep's own scaling: 20 equal cases of a short hover-and-gust flight (8 s, the
# gusted flight only). Run it with -j 1 and -j 2 (and mpirun -np 1 / -np 2) into fresh folders
# and compare summary.json's run.wall_s. Issue 14's goal: 2 workers <= 0.55 of 1 worker's time.
study: spinner-gust
set:
  study.still_air: false
  study.duration_s: 8.0
  study.gust_on_s: 2.0
seeds: {from: 1, count: 20}
figures:
  max_deviation_m: max_deviation_m
