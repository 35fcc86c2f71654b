from . import (
    features,
    in_scene,
    lccp,
    region_growing,
    scan,
    segment,
    sidecar,
    supervoxels,
)
