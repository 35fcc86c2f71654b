"""Execute grasps in pybullet with a floating gripper: settle, approach, close, lift, hold, shake.

One trial per grasp, each in a freshly reset world (table, object, gripper), so trials are
independent and the same grasp, protocol and seed give the same result. The gripper base is
driven by a fixed constraint whose target follows the protocol's path; the fingers by
force-limited velocity motors (the gripper's `max_force`).

Verdicts (first that applies):
- "collision_on_approach": the gripper intersects the object or the table at the pre-grasp, is
  blocked on the way in, pushes the object more than the tolerance, or presses on the table;
- "missed": after closing, not both fingers touch the object (or the jaws closed fully);
- "dropped_on_lift": the object was lost (no contact, back on the table, or moved more than
  `drop_slip` in the hand) while lifting or during the hold;
- "dropped_on_shake": the same during the shakes;
- "unreachable" (arm mode only): no collision-free motion of the arm to the pre-grasp;
otherwise success.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from grasptool.grasp_types import Grasp, Gripper
from grasptool.sim.gripper_urdf import GripperModel, gripper_model
from grasptool.sim.objects import CollisionMesh, add_object, add_table, collision_mesh, mesh_pose, quiet_stdout
from grasptool.sim.protocol import ObjectPhysics, Protocol

REASONS = ("collision_on_approach", "missed", "dropped_on_lift", "dropped_on_shake", "unreachable")
_AXES = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}


@dataclass(frozen=True)
class SimObject:
    """The object to grasp: its mesh (mesh frame) placed at `position`/`quaternion` (xyzw) in the
    grasps' frame, standing on a table whose top is at z = `table_height` (default: the lowest
    point of the placed mesh)."""

    mesh: Path
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quaternion: np.ndarray = field(default_factory=lambda: np.array([0.0, 0, 0, 1]))
    scale: float = 1.0
    table_height: float | None = None
    name: str = ""


@dataclass
class TrialResult:
    index: int
    success: bool
    reason: str | None
    phase: str  # last phase reached
    slip_distance: float  # m, object motion relative to the gripper from closed to the end
    time_held: float  # s simulated with the object in the hand after closing
    contact_count: int  # gripper-object contact points when closed
    contact_count_end: int
    grip_opening: float | None  # m between the pads when closed (parallel grippers)
    object_lift: float  # m the object's centre rose above where it rested
    sim_time: float
    wall_time: float
    grasp: dict
    detail: str | None = None  # e.g. why the arm could not reach the pre-grasp

    def to_json(self) -> dict:
        d = asdict(self)
        for k in ("slip_distance", "time_held", "object_lift", "sim_time", "wall_time"):
            d[k] = round(float(d[k]), 6)
        if d["grip_opening"] is not None:
            d["grip_opening"] = round(float(d["grip_opening"]), 6)
        return d


def require_display() -> None:
    """pybullet's GUI ends the process (exit 1, "cannot connect to X server") when there is no
    display; say so before, as an input error, so nothing is half-written."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        from grasptool.errors import InputError

        raise InputError("--gui needs a display (DISPLAY is not set): run without --gui, "
                         "or under a virtual one: xvfb-run -a grasptool execute ... --gui")


def _unrotate(q, v: np.ndarray) -> np.ndarray:
    """`v` rotated by the inverse of the unit quaternion `q` (xyzw): R(q)^T v, as scipy's
    Rotation.from_quat(q).inv().apply(v) gives it (to rounding), without its per-call cost."""
    x, y, z, w = q
    n = x * x + y * y + z * z + w * w
    s = 2.0 / n
    xx, yy, zz = s * x * x, s * y * y, s * z * z
    xy, xz, yz, wx, wy, wz = s * x * y, s * x * z, s * y * z, s * w * x, s * w * y, s * w * z
    a, b, c = v
    return np.array([(1 - yy - zz) * a + (xy + wz) * b + (xz - wy) * c,
                     (xy - wz) * a + (1 - xx - zz) * b + (yz + wx) * c,
                     (xz + wy) * a + (yz - wx) * b + (1 - xx - yy) * c])


def _pose_inv(pos, orn):
    r = Rotation.from_quat(orn).inv()
    return -r.apply(pos), r


@dataclass
class _TrialState:
    """What one trial has reached so far; its TrialResult is made from it."""

    phase: str = "approach"  # the phase being run
    contacts: int = 0  # finger-object contact points when closed
    opening: float | None = None
    rest: np.ndarray | None = None  # the object's settled position
    closed_rel: np.ndarray | None = None  # the object in the gripper's frame when closed
    t_closed: float | None = None
    slip: float = 0.0
    lost_for: float = 0.0  # simulated seconds without gripper-object contact


def _client(mode):
    """A pybullet client whose functions are bound to it once (pybullet_utils' BulletClient
    looks every call up and binds the client id again, a few microseconds per step and check)."""
    import pybullet_utils.bullet_client as bc

    class Client(bc.BulletClient):
        def __getattr__(self, name):
            attribute = super().__getattr__(name)
            if name != "disconnect":  # disconnecting marks the client gone: never a cached call
                self.__dict__[name] = attribute
            return attribute

    return Client(connection_mode=mode)


class GraspSimulator:
    """Runs trials of one object with one gripper. `frame_callback(sim, t)` is called every
    `frame_period` simulated seconds (video / logs)."""

    def __init__(self, obj: SimObject, gripper: Gripper, protocol: Protocol, physics: ObjectPhysics,
                 gui: bool = False, frame_callback: Callable | None = None, frame_period: float = 0.1,
                 robot=None):
        """`robot` (a grasptool.robots.Robot) switches to arm mode: the robot carries the gripper."""
        import pybullet

        self.obj, self.gripper, self.protocol, self.physics = obj, gripper, protocol, physics
        self.robot = robot
        self.arm = None
        self.mesh: CollisionMesh = collision_mesh(obj.mesh, physics, obj.scale)
        self.model: GripperModel = gripper_model(gripper)
        self._dir = tempfile.TemporaryDirectory(prefix="grasptool-sim-")
        self.urdf = Path(self._dir.name) / f"{gripper.name}.urdf"
        self.urdf.write_text(self.model.urdf)
        self._stdout_saved = None
        if gui:
            require_display()
            # the GUI's render thread prints driver lines on the C stdout at any time: send them
            # to stderr while the window is open, so stdout stays the tool's
            sys.stdout.flush()
            self._stdout_saved = os.dup(1)
            os.dup2(2, 1)
        with quiet_stdout():  # the engine prints its start-up line (and, in GUI mode, its GL driver) on the C stdout
            self.p = _client(pybullet.GUI if gui else pybullet.DIRECT)
        self.gui = gui
        self.frame_callback = frame_callback
        self.frame_period = frame_period
        self.visuals = gui or frame_callback is not None
        self.t = 0.0
        self.steps = 0
        self._torques = {}
        self.table_height = self._table_height()

    def close(self) -> None:
        try:
            with quiet_stdout():  # the GUI's threads report their shutdown on the C stdout
                self.p.disconnect()
        except Exception:  # noqa: BLE001 - already gone
            pass
        if self._stdout_saved is not None:
            os.dup2(self._stdout_saved, 1)
            os.close(self._stdout_saved)
            self._stdout_saved = None
        self._dir.cleanup()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ---- world -------------------------------------------------------------------------------
    def _table_height(self) -> float:
        if self.obj.table_height is not None:
            return float(self.obj.table_height)
        import trimesh

        verts = trimesh.load(self.mesh.visual_file, force="mesh").vertices
        world = Rotation.from_quat(self.obj.quaternion).apply(verts) + self.obj.position
        return float(world[:, 2].min())

    def _build(self, grasp: Grasp):
        p, ph, pr = self.p, self.physics, self.protocol
        p.resetSimulation()
        p.setGravity(0, 0, -9.81)
        p.setPhysicsEngineParameter(fixedTimeStep=pr.time_step, numSolverIterations=pr.solver_iterations,
                                    deterministicOverlappingPairs=1, **pr.engine_keywords())
        self.t, self.steps, self._next_frame = 0.0, 0, 0.0
        self._torques: dict[int, float] = {}
        self.table = add_table(p, ph, self.obj.position[:2], self.table_height, visual=self.visuals)
        self.body = add_object(p, self.mesh, ph, self.obj.position, self.obj.quaternion, visual=self.visuals)
        pre = grasp.position - grasp.approach * pr.pregrasp_offset
        self.orn = grasp.quaternion.tolist()
        self.grip = p.loadURDF(str(self.urdf), pre.tolist(), self.orn, flags=p.URDF_USE_INERTIA_FROM_FILE)
        for j in self.model.joints:
            p.changeDynamics(self.grip, j, lateralFriction=pr.finger_friction, jointDamping=0.0)
            p.setJointMotorControl2(self.grip, j, p.VELOCITY_CONTROL, targetVelocity=0, force=self._joint_force(j))
        p.changeDynamics(self.grip, -1, lateralFriction=pr.finger_friction)
        self._couple_fingers()
        if self.robot is not None:
            from grasptool.sim.arm import ArmDriver, arm_base_pose

            base = arm_base_pose(self.obj.position, self.table_height, pr.arm_base_offset)
            self.arm = ArmDriver(p, self.robot, base, max_force=pr.arm_max_force)
            self.arm.attach(self.grip)
            return
        self.cid = p.createConstraint(self.grip, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pre.tolist(),
                                      childFrameOrientation=self.orn)
        p.changeConstraint(self.cid, pre.tolist(), self.orn, maxForce=pr.base_max_force)

    def _couple_fingers(self) -> None:
        """Gear the two fingers' drive joints together (ratio 1:1), as the linkage of a
        single-motor gripper does: they close symmetrically, so the grip centres an object
        instead of one finger shoving it out when its contact has the shorter lever."""
        p, (a, b) = self.p, self.model.proximal
        cid = p.createConstraint(self.grip, a, self.grip, b, p.JOINT_GEAR, [0, 1, 0], [0, 0, 0], [0, 0, 0])
        p.changeConstraint(cid, gearRatio=-1.0, maxForce=10 * self._joint_force(a), erp=0.8)

    def _joint_force(self, j: int) -> float:
        g = self.gripper
        if self.model.kind == "parallel":
            return g.max_force
        return g.max_force * self.gripper.finger_depth  # torque at the hinge for max_force at the tip

    # ---- stepping ----------------------------------------------------------------------------
    def _step(self, n: int = 1) -> None:
        p, dt = self.p, self.protocol.time_step
        step, torque, grip = p.stepSimulation, p.setJointMotorControlArray, self.grip
        for _ in range(n):
            if self._torques:  # explicit torques last one step: re-apply them
                torque(grip, list(self._torques), p.TORQUE_CONTROL, forces=list(self._torques.values()))
            step()
            self.steps += 1
            self.t += dt
            if self.frame_callback is not None and self.t >= self._next_frame:
                self._next_frame += self.frame_period
                self.frame_callback(self, self.t)
            if self.gui:
                time.sleep(dt)

    def _move(self, target) -> None:
        """Set the gripper's target position (world); the orientation stays the grasp's."""
        if self.arm is not None:
            self.arm.track(target, self.orn)
            return
        self.p.changeConstraint(self.cid, list(map(float, target)), self.orn, maxForce=self.protocol.base_max_force)

    def _steps_for(self, seconds: float) -> int:
        return max(int(round(seconds / self.protocol.time_step)), 0)

    def gripper_pose(self):
        """World pose of the grasp frame on the palm (position, xyzw)."""
        pos, orn = self.p.getBasePositionAndOrientation(self.grip)
        return np.array(pos), np.array(orn)

    def object_pose(self):
        pos, orn = self.p.getBasePositionAndOrientation(self.body)
        return np.array(pos), np.array(orn)

    def _relative_object(self) -> np.ndarray:
        gp, go = self.p.getBasePositionAndOrientation(self.grip)
        op, _ = self.p.getBasePositionAndOrientation(self.body)
        return _unrotate(go, np.subtract(op, gp))

    def _contacts(self, links=None) -> list:
        pts = self.p.getContactPoints(self.grip, self.body)
        if links is None:
            return pts
        return [c for c in pts if c[3] in links]

    def _table_force(self) -> float:
        pts = self.p.getContactPoints(self.grip, self.table)
        return float(sum(c[9] for c in pts))

    # ---- the protocol ------------------------------------------------------------------------
    def run(self, grasp: Grasp, index: int = 0) -> TrialResult:
        """One trial of `grasp` (the `index`-th, which seeds its perturbation): the phases in
        order, each returning the verdict that ends the trial or None to go on."""
        wall0 = time.perf_counter()
        self.arm_plan = None
        g = self._fingertips_at_origin(self._perturb(grasp, index))
        self._build(g)
        trial = _TrialState()
        reason = (self._settle_and_reach(g, trial) or self._approach(g, trial) or self._close_on(trial)
                  or self._lift_and_hold(g, trial) or self._shake(g, trial))
        if reason is None:
            trial.phase = "end"
            self._dropped(trial)
        return self._trial_result(index, grasp, trial, reason, wall0)

    def _trial_result(self, index: int, grasp: Grasp, trial: _TrialState, reason: str | None,
                      wall0: float) -> TrialResult:
        op, _ = self.object_pose()
        lift = 0.0 if trial.rest is None else float(op[2] - trial.rest[2])
        held = 0.0 if trial.t_closed is None else self.t - trial.t_closed
        plan = self.arm_plan
        return TrialResult(index, reason is None, reason, trial.phase, float(trial.slip),
                           float(held if reason not in ("collision_on_approach", "missed") else 0.0),
                           int(trial.contacts), len(self._contacts()), trial.opening, lift,
                           self.t, time.perf_counter() - wall0, grasp.to_json(),
                           plan.reason if (plan is not None and reason == "unreachable") else None)

    def _pregrasp(self, g: Grasp) -> np.ndarray:
        return g.position - g.approach * self.protocol.pregrasp_offset

    def _settle_and_reach(self, g: Grasp, trial: _TrialState) -> str | None:
        """Refuse a pre-grasp pose already inside the object or the table, let the object
        settle, and in arm mode bring the arm to the pre-grasp."""
        if self.arm is None and self._intersects():
            return "collision_on_approach"
        self._step(self._steps_for(self.protocol.settle_time))
        trial.rest, _ = self.object_pose()
        if self.arm is not None:
            trial.phase = "reach"
            reason = self._reach(self._pregrasp(g), trial.rest)
            if reason:
                return reason
            trial.phase = "approach"
        return None

    def _approach(self, g: Grasp, trial: _TrialState) -> str | None:
        """From the pre-grasp straight to the grasp at the approach speed, checked every 4 steps."""
        pr = self.protocol
        start = self._pregrasp(g)
        n = max(self._steps_for(pr.pregrasp_offset / pr.approach_speed), 1)
        for i in range(1, n + 1):
            target = start + (g.position - start) * (i / n)
            self._move(target)
            self._step()
            if i % 4 == 0 or i == n:
                if self._approach_blocked(target, trial.rest):
                    return "collision_on_approach"
        self._move(g.position)
        self._step(self._steps_for(0.05))
        if self._approach_blocked(g.position, trial.rest):
            return "collision_on_approach"
        return None

    def _close_on(self, trial: _TrialState) -> str | None:
        """Close the fingers: both must touch the object, and a parallel gripper must not close
        fully."""
        trial.phase = "close"
        self._close()
        left = self._contacts(set(self.model.left))
        right = self._contacts(set(self.model.right))
        trial.contacts = len(left) + len(right)
        if self.model.kind == "parallel":
            q = [self.p.getJointState(self.grip, j)[0] for j in self.model.joints]
            travel = (self.gripper.max_opening - self.gripper.min_opening) / 2
            trial.opening = float(self.gripper.max_opening - sum(q))
            fully_closed = min(q) >= travel - 1e-3
        else:
            fully_closed = False
        if not left or not right or fully_closed:
            return "missed"
        trial.closed_rel = self._relative_object()
        trial.t_closed = self.t
        return None

    def _check_steps(self) -> int:
        return max(self._steps_for(self.protocol.check_every), 1)

    def _lift_and_hold(self, g: Grasp, trial: _TrialState) -> str | None:
        """Lift by lift_height at the lift speed, then hold for hold_time."""
        pr = self.protocol
        trial.phase = "lift"
        base = g.position.copy()  # the target, not the sagging measured pose
        lift_n = max(self._steps_for(pr.lift_height / pr.lift_speed), 1)
        up = np.array([0.0, 0.0, pr.lift_height])
        check_n = self._check_steps()
        for i in range(1, lift_n + 1):
            self._move(base + up * (i / lift_n))
            self._step()
            if i % check_n == 0 and self._dropped(trial):
                return "dropped_on_lift"
        trial.phase = "hold"
        hold_n = self._steps_for(pr.hold_time)
        if pr.hold_check_every is not None:  # opt-in: a coarser check in the hold (docs/execute.md)
            check_n = max(self._steps_for(pr.hold_check_every), 1)
        done_n = 0
        while done_n < hold_n:
            k = min(check_n, hold_n - done_n)
            self._step(k)
            done_n += k
            if self._dropped(trial, pr.check_every if pr.hold_check_every is None else k * pr.time_step):
                return "dropped_on_lift"
        return None

    def _shake(self, g: Grasp, trial: _TrialState) -> str | None:
        """Shake about the lifted pose along each of the protocol's axes in turn."""
        pr = self.protocol
        trial.phase = "shake"
        top = g.position.copy() + np.array([0.0, 0.0, pr.lift_height])
        check_n = self._check_steps()
        period_n = self._steps_for(pr.shake_cycles / pr.shake_frequency)
        for axis in pr.shake_axes:
            for i in range(1, period_n + 1):
                s = pr.shake_amplitude * math.sin(2 * math.pi * pr.shake_frequency * i * pr.time_step)
                self._move(top + _AXES[axis] * s)
                self._step()
                if i % check_n == 0 and self._dropped(trial):
                    return "dropped_on_shake"
            self._move(top)
        if period_n and pr.shake_axes:
            self._step(check_n)
            if self._dropped(trial):
                return "dropped_on_shake"
        return None

    def _dropped(self, trial: _TrialState, since: float | None = None) -> bool:
        """Lost: no contact with the gripper for `lost_contact_time`, back on the table once
        lifted, or moved more than `drop_slip` in the hand. An object that only swings
        about a pinch is still held (its slip is reported). Updates the trial's slip. `since`:
        the seconds since the last check (default check_every)."""
        pr = self.protocol
        pts = self._contacts()  # read once: nothing between here and the next step changes them
        self._update_fingers(pts)
        rel = self._relative_object()
        trial.slip = float(np.linalg.norm(rel - trial.closed_rel))
        if pts:
            trial.lost_for = 0.0
        else:
            trial.lost_for += pr.check_every if since is None else since
        on_table = trial.phase != "lift" and bool(self.p.getContactPoints(self.body, self.table))
        return trial.slip > pr.drop_slip or on_table or trial.lost_for >= pr.lost_contact_time - 1e-9

    def _intersects(self) -> bool:
        self.p.performCollisionDetection()
        return bool(self.p.getClosestPoints(self.grip, self.body, 0.0) or
                    self.p.getClosestPoints(self.grip, self.table, 0.0))

    def _reach(self, pre: np.ndarray, rest: np.ndarray) -> str | None:
        """Arm mode: plan from home to the pre-grasp and play the path. Returns a failure
        reason ("unreachable", "collision_on_approach") or None."""
        from grasptool.sim.arm import plan_to

        pr = self.protocol
        tool = np.eye(4)
        tool[:3, :3] = Rotation.from_quat(self.orn).as_matrix()
        tool[:3, 3] = pre
        plan = plan_to(self.robot, self.arm.base, tool, self._obstacles(), planner=pr.arm_planner,
                       time_limit=pr.arm_plan_time, seed=pr.seed)
        self.arm_plan = plan
        if not plan.solved:
            return "unreachable"
        t_end = float(plan.times[-1])
        n = max(self._steps_for(t_end), 1)
        others = (self.body, self.table)
        for i in range(1, n + 1):
            t = t_end * i / n
            q = np.array([np.interp(t, plan.times, plan.path[:, k]) for k in range(plan.path.shape[1])])
            self.arm.command(q)
            self._step()
            if i % 4 == 0 or i == n:
                hit = any(c[9] > pr.table_contact_force for o in others for c in self.p.getContactPoints(self.arm.body, o))
                op, _ = self.object_pose()
                if hit or np.linalg.norm(op - rest) > pr.approach_push_tolerance or \
                        sum(c[9] for c in self._contacts()) > pr.approach_contact_force:
                    return "collision_on_approach"
        self._step(self._steps_for(0.3))
        gp, _ = self.gripper_pose()
        if np.linalg.norm(gp - pre) > pr.approach_track_tolerance:
            plan.reason = f"the arm stopped {np.linalg.norm(gp - pre):.3f} m short of the pre-grasp"
            return "unreachable"
        return None

    def _obstacles(self) -> list[dict]:
        """The table and the object's world bounding box, as planning-scene boxes."""
        import trimesh

        size = np.asarray(self.physics.table_size, float)
        table_pos = [self.obj.position[0], self.obj.position[1], self.table_height - size[2] / 2]
        mp, mq = mesh_pose(self.p, self.body, self.mesh)
        verts = Rotation.from_quat(mq).apply(trimesh.load(self.mesh.visual_file, force="mesh").vertices) + mp
        lo, hi = verts.min(axis=0), verts.max(axis=0)
        return [{"name": "table", "type": "box", "pose": [*map(float, table_pos), 0, 0, 0, 1], "size": size.tolist()},
                {"name": "object", "type": "box", "pose": [*map(float, (lo + hi) / 2), 0, 0, 0, 1],
                 "size": (hi - lo + 0.01).tolist()}]

    def _fingertips_at_origin(self, grasp: Grasp) -> Grasp:
        """The grasp frame's origin is the midpoint between the fingertips *at closing*
        (DESIGN.md). Prismatic fingers keep their depth; revolute fingers swing their tips back
        towards the palm as they close, by L (1 - cos θ) with sin θ = (max_opening - width) / 2L
        for straight fingers of length L closing to `width`. The gripper goes in that much
        further, so its tips close where the grasp says."""
        if self.model.kind == "parallel":
            return grasp
        g = self.gripper
        length = g.finger_depth
        s = np.clip((g.max_opening - grasp.width) / (2 * length), 0.0, 1.0)
        back = length * (1.0 - math.sqrt(1.0 - s * s))
        return Grasp(grasp.position + grasp.approach * back, grasp.quaternion, grasp.width, grasp.score,
                     grasp.metrics)

    def _perturb(self, grasp: Grasp, index: int) -> Grasp:
        pr = self.protocol
        if pr.position_noise == 0 and pr.rotation_noise == 0:
            return grasp
        rng = np.random.default_rng([pr.seed, index])
        pos = grasp.position + rng.normal(0.0, pr.position_noise, 3)
        rot = Rotation.from_rotvec(rng.normal(0.0, pr.rotation_noise, 3)) * Rotation.from_quat(grasp.quaternion)
        return Grasp(pos, rot.as_quat(), grasp.width, grasp.score, grasp.metrics)

    def _approach_blocked(self, target, rest) -> bool:
        pr = self.protocol
        gp, _ = self.gripper_pose()
        if np.linalg.norm(gp - target) > pr.approach_track_tolerance:
            return True
        op, _ = self.object_pose()
        if np.linalg.norm(op - rest) > pr.approach_push_tolerance:
            return True
        if sum(c[9] for c in self._contacts()) > pr.approach_contact_force:
            return True  # pressing on the object (e.g. a finger landing on top of it)
        return self._table_force() > pr.table_contact_force

    def _close(self) -> None:
        """Close the fingers until they stall (or `close_time` runs out); see `_update_fingers`."""
        pr, m = self.protocol, self.model
        n = max(self._steps_for(pr.close_time), 1)
        self._curling: set[int] = set()
        self._gripping: set[int] = set()
        for finger in (m.left, m.right):
            self._free(finger)
        stall_needed = self._steps_for(0.1)
        stalled = 0
        for i in range(n):
            self._step()
            if i % 2:
                continue
            self._update_fingers(self._contacts())
            vels = [abs(s[1]) for s in self.p.getJointStates(self.grip, m.joints)]
            stalled = stalled + 2 if max(vels) < 0.05 * self._finger_speed() else 0
            if i > stall_needed and stalled >= stall_needed:
                break
        self._step(self._steps_for(0.05))

    def _finger_speed(self) -> float:
        pr = self.protocol
        return pr.close_speed / self.gripper.finger_depth if self.model.kind != "parallel" else pr.close_speed

    def _update_fingers(self, pts: list) -> None:
        """Per finger: free -> force-limited velocity motor; touching -> explicit grip force.

        Free fingers move under velocity motors (speed-limited, as a real drive). Once both
        fingers touch the object, each gets the gripper's force (a torque for revolute joints)
        as an explicit joint torque re-applied every step: bullet's iterative solver lets a velocity
        motor fall well short of its force limit against contacts (measured: 50 N of 235 N at
        30 iterations); an explicit torque is exact at any iteration count. When a finger loses
        its contact both go back to their velocity motors, so nothing snaps shut at full torque.

        Under-actuated fingers: the distal phalanx is held straight (as a tendon-and-spring
        finger does in free motion) until its proximal phalanx touches the object; then it
        curls on with half the proximal torque, wrapping the object. A finger that meets the
        object with its tip only stays straight and pinches (curling then would push the
        proximal phalanx back open and eject the object). `pts`: the gripper-object contact
        points after the last step."""
        under = self.model.kind != "parallel"
        fingers = (self.model.left, self.model.right)
        links = {c[3] for c in pts}
        touching = [not links.isdisjoint(f) for f in fingers]
        for finger in fingers:
            prox = finger[0]
            if under and prox not in self._curling and prox in links:
                self._curling.add(prox)
            # the grip force only once the object is between both fingers: a lone finger at
            # full force would fling a standing object before the other one arrives (a real
            # drive pushes it at its closing speed, as the velocity motor does)
            if all(touching):
                self._gripping.add(prox)
                self._grip(finger, distal=under and prox in self._curling)
            elif prox in self._gripping:
                self._gripping.discard(prox)
                self._free(finger)

    def _free(self, finger: tuple[int, ...]) -> None:
        """Velocity motors close the finger; the distal joints curl or hold straight."""
        p, speed = self.p, self._finger_speed()
        for j in finger:
            self._torques.pop(j, None)
        p.setJointMotorControl2(self.grip, finger[0], p.VELOCITY_CONTROL, targetVelocity=speed,
                                force=self._joint_force(finger[0]))
        dist = list(finger[1:])
        if not dist:
            return
        if finger[0] in self._curling:
            p.setJointMotorControlArray(self.grip, dist, p.VELOCITY_CONTROL, targetVelocities=[speed] * len(dist),
                                        forces=[self._joint_force(j) * 0.5 for j in dist])
        else:
            # a stiff servo at the straight pose: the finger's mechanical stop (bullet's joint
            # limits give way under the proximal motor's push)
            p.setJointMotorControlArray(self.grip, dist, p.POSITION_CONTROL, targetPositions=[0.0] * len(dist),
                                        forces=[self._joint_force(j) * 2.0 for j in dist],
                                        positionGains=[1.0] * len(dist), velocityGains=[1.0] * len(dist))

    def _grip(self, finger: tuple[int, ...], distal: bool) -> None:
        """Explicit grip torques on the finger (applied in every `_step`)."""
        joints = [finger[0]] + (list(finger[1:]) if distal else [])
        new = [j for j in joints if j not in self._torques]
        if not new:
            return
        self.p.setJointMotorControlArray(self.grip, new, self.p.VELOCITY_CONTROL, forces=[0.0] * len(new))
        for j in new:
            self._torques[j] = self._joint_force(j) * (1.0 if j == finger[0] else 0.5)


@dataclass
class ExecutionSummary:
    trials: list[TrialResult]
    wall_time: float

    @property
    def success_rate(self) -> float:
        return sum(t.success for t in self.trials) / len(self.trials) if self.trials else 0.0

    @property
    def trials_per_second(self) -> float:
        return len(self.trials) / self.wall_time if self.wall_time > 0 else 0.0


def execute_grasps(grasps: list[Grasp], obj: SimObject, gripper: Gripper, protocol: Protocol,
                   physics: ObjectPhysics, gui: bool = False, frame_callback=None,
                   frame_period: float = 0.1, robot=None) -> ExecutionSummary:
    """One trial per grasp (in order), each in a fresh world; `robot` for arm mode."""
    t0 = time.perf_counter()
    with GraspSimulator(obj, gripper, protocol, physics, gui=gui, frame_callback=frame_callback,
                        frame_period=frame_period, robot=robot) as sim:
        trials = [sim.run(g, i) for i, g in enumerate(grasps)]
    return ExecutionSummary(trials, time.perf_counter() - t0)
