# Franka Emika hand: 80 mm max opening (2 x 40 mm), 20 mm wide fingers.
name: franka_hand
kind: parallel
description: Franka Emika Panda hand
max_opening: 0.080
min_opening: 0.0
finger_width: 0.020
finger_thickness: 0.012
finger_depth: 0.050
palm_depth: 0.060
palm_width: 0.200
palm_height: 0.060
max_force: 70.0
mass: 0.73
