"""Virtual depth camera: render meshes standing on a table into partial point clouds.

One module per job, their names loaded on first use (lazy_loader, __init__.pyi):
- camera: the camera model (intrinsics, seeded sensor noise, dropout, quantisation), its pose,
  views around the objects and the two-camera rig;
- tabletop: the table and the objects standing on it;
- renderer: the ray-casting renderer (open3d) with the sensor model;
- scans: a rendered scan, its ground-truth record, merging several cameras;
- files: a scan written with its sidecar, and the scene of a sidecar rebuilt.
"""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
