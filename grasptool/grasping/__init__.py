"""Grasp synthesis: each module takes a Cloud and a Gripper and returns a GraspResult."""
