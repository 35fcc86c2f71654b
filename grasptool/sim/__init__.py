"""Grasp execution in pybullet: gripper URDFs, object dynamics, the lift-and-hold protocol.

The submodules load on first use (lazy_loader, names in __init__.pyi): `from grasptool import sim`
costs nothing, `sim.<module>.<name>` imports that one module when it is first reached.
"""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
