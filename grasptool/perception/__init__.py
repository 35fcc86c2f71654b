"""Perception: pre-processing (segment), geometric features, the virtual depth camera (scan).

The submodules load on first use (lazy_loader, names in __init__.pyi): `from grasptool import perception`
costs nothing, `perception.<module>.<name>` imports that one module when it is first reached.
"""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
