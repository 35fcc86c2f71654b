"""Motion planning: `Planner(robot, scene)` plans many motions in one process (see
`grasptool.planning.api`); `planners.plan_motion` plans one.

The submodules load on first use (lazy_loader, names in __init__.pyi), so importing one of them,
or the package on a machine without the OMPL extension, stays cheap.
"""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
