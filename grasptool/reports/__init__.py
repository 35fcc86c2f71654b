"""Reports: thesis tables side by side with ours, the corpus's pictures, plots (the drawing itself
is grasptool.pictures).

The submodules load on first use (lazy_loader, names in __init__.pyi): `from grasptool import reports`
costs nothing, `reports.<module>.<name>` imports that one module when it is first reached.
"""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
