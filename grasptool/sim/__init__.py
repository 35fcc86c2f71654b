"""Grasp execution in pybullet: gripper URDFs, object dynamics, the lift-and-hold protocol."""
