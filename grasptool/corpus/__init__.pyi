from . import (
    build,
    camera_frame,
    objects,
    public,
)
