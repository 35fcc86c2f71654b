from . import (
    dh_urdf,
    robot,
    spheres,
    urdf_model,
)
