from . import (
    draw,
    draw_motion,
    files,
    mcap_features,
)
