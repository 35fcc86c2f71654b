# Robotiq 2F-85: 85 mm stroke, 22 mm wide finger pads.
name: robotiq_2f85
kind: parallel
description: Robotiq 2F-85 adaptive parallel gripper (used in parallel mode)
max_opening: 0.085
min_opening: 0.0
finger_width: 0.022
finger_thickness: 0.010
finger_depth: 0.045
palm_depth: 0.090
palm_width: 0.150
palm_height: 0.070
max_force: 235.0
mass: 0.9
