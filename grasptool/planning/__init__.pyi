from . import (
    api,
    bench_report,
    benchmark,
    checker,
    draw,
    fidelity,
    grasp_approach,
    motion_request,
    planners,
    pybullet_check,
    queries,
    scene,
    trajectory,
    trajectory_log,
)
from .api import Planner
