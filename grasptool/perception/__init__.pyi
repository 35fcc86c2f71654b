from . import (
    features,
    in_scene,
    lccp,
    region_growing,
    scan,
    segment,
    segment_methods,
    sidecar,
    supervoxels,
)
