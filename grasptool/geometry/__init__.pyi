from . import (
    boxes,
    clusters,
    planes,
    timing,
    voxels,
)
