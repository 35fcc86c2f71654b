"""Geometry toolkit: the small shapes and searches every layer above uses (planes, clusters,
voxels, oriented boxes, neighbours, rotations, timing). It imports only numpy and the libraries
each module names, never another grasptool package: it is the lowest layer.

The submodules load on first use (lazy_loader, names in __init__.pyi), as in every package here.
"""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
