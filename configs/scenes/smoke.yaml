# A small, easy problem for tests and the smoke study: the UR5 swings over a box on its table.
name: smoke
description: UR5 moves its gripper from one side of a box to the other (joint-space start and goal)
source: test problem (not from the thesis)
obstacles:
  - {name: table, type: box, size: [1.2, 1.4, 0.05], pose: [0.3, 0.0, -0.025, 0, 0, 0, 1], color: [0.55, 0.4, 0.25, 1]}
  - {name: box, type: box, size: [0.2, 0.2, 0.3], pose: [0.5, 0.0, 0.15, 0, 0, 0, 1]}
problems:
  ur5:
    base: [0, 0, 0, 0, 0, 1, 0]     # yawed by pi so the arm faces +x
    start: {joints: [-0.9, -1.2, 1.5, -1.9, -1.5708, 0.0]}
    goal: {joints: [0.9, -1.2, 1.5, -1.9, -1.5708, 0.0]}
