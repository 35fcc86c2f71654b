"""File formats: clouds, grasp JSON, MCAP logs, meshes. Knows formats, not algorithms.

The submodules load on first use (lazy_loader, names in __init__.pyi): `from grasptool import io`
costs nothing, `io.<module>.<name>` imports that one module when it is first reached.
"""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
