# Lacquey Fetch: the under-actuated two-finger gripper of the thesis (Fig 4.1 b, Fig 6.1).
# The thesis gives no dimensions; these are approximate, from the product's published size.
name: lacquey_fetch
kind: underactuated
description: Lacquey Fetch under-actuated two-finger gripper (two phalanges per finger)
max_opening: 0.115
min_opening: 0.0
finger_width: 0.030
finger_thickness: 0.015
finger_depth: 0.090
palm_depth: 0.060
palm_width: 0.160
palm_height: 0.060
max_force: 40.0
mass: 1.0
phalanges: 2
