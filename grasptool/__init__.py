"""grasptool: feature-based fast grasping of unknown objects from point clouds."""

__version__ = "0.1.0"
