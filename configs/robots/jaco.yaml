# Kinova JACO (6-DOF, curved 60-degree wrist) with its 3-finger hand (ICAR 2017 study).
name: jaco
description: Kinova JACO from Kinova's DH parameters; joints 1, 4, 5, 6 limited to one turn each way of zero
urdf: jaco.urdf           # under grasptool/robots/urdf/
tool_link: tcp            # end of the hand (D6 in Kinova's DH table)
home: [0.0, 2.9, 1.0, -2.07, 1.4, 0.0]   # radians (DH angles), the IK reference
sphere_spacing: 1.0       # collision sphere centres at most this many link radii apart
allowed_collisions: []    # only adjacent links are skipped
