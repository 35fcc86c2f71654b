# A tiny study for tests: all 23 planners, one run each, 1 s, on the smoke scene.
name: smoke
description: every planner once on the smoke problem (UR5 swings over a box)
source: test study
runs: 1                      # runs per planner
time_limits: [1.0]           # seconds per run
seed: 0                      # run k uses seed + k + 1; IK of pose goals uses seed
longest_valid_segment_fraction: 0.005   # OMPL motion-check resolution (fraction of the space extent)
simplify: true               # OMPL path simplification (re-validated; the raw path is kept if it fails)
benchmarks:
  - {name: S1, scene: smoke, robots: [ur5]}
planners: {}                 # OMPL defaults for every planner
