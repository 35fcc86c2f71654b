# KUKA LWR 4+ (7-DOF) with a two-finger parallel gripper (ICAR 2017 study).
name: lwr4
description: KUKA LWR 4+ from its standard DH parameters; joint limits from the data sheet (+-170/120 deg)
urdf: lwr4.urdf           # under grasptool/robots/urdf/
tool_link: tcp            # grasp frame between the fingertips
home: [0.0, 0.5236, 0.0, -1.5708, 0.0, 1.0472, 0.0]   # radians, the IK reference
sphere_spacing: 1.0       # collision sphere centres at most this many link radii apart
# the forearm and the flange meet at the wrist ball whatever joint 6 does
allowed_collisions:
  - [link5, link7]
