from . import (
    api,
    bench_report,
    benchmark,
    checker,
    draw,
    fidelity,
    planners,
    pybullet_check,
    queries,
    scene,
    trajectory,
)
from .api import Planner
