from . import (
    boxes,
    clusters,
    morphology,
    neighbours,
    planes,
    rotations,
    timing,
    voxels,
)
