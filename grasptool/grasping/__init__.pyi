# Loaded on first use (lazy_loader.attach_stub in __init__.py); the registry and plan() live in
# __init__.py itself.
from . import (
    auto,
    baseline,
    boundary,
    clearance,
    concavity,
    cshape,
    pca,
    pinch_statics,
    quality,
    scene_plan,
)
