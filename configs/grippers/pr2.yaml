# PR2 parallel gripper (thesis Fig 4.1 c): about 90 mm opening, short fingertips.
name: pr2
kind: parallel
description: Willow Garage PR2 parallel-jaw gripper
max_opening: 0.090
min_opening: 0.0
finger_width: 0.020
finger_thickness: 0.010
finger_depth: 0.040
palm_depth: 0.070
palm_width: 0.120
palm_height: 0.050
max_force: 100.0
mass: 0.9
