"""Pictures of grasptool's outputs: a grasp, scene-grasp or trajectory JSON drawn on its cloud or
among its obstacles (`files.draw_file`, what `grasptool show` and `make reproduce-pictures` call),
with the algorithm's intermediate features read back from its MCAP log (`mcap_features`).

Library code below `commands/` and `reports/`: both call it, it calls neither. The submodules load
on first use (lazy_loader, names in __init__.pyi), so `from grasptool import pictures` costs nothing
until a picture is drawn (matplotlib loads then).
"""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
