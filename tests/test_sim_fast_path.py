"""The trial's fast path (one contact query per check, the client's functions bound once, the
object's pose in the hand without scipy) gives the very records of the straightforward one.

`Reference` is the simulator as it was written before the speed-up: every finger's contacts
queried on their own, pybullet_utils' BulletClient, scipy's Rotation, one joint state per call.
The trials cover both gripper kinds and every phase a trial can end in."""

from __future__ import annotations

import numpy as np
import pybullet_utils.bullet_client as bc
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from grasptool.grasp_types import Grasp, load_gripper
from grasptool.sim.execute import GraspSimulator, SimObject, _unrotate
from grasptool.sim.protocol import load_object_physics, load_protocol

PROTOCOL = load_protocol(overrides={"hold_time": 2.0, "shake_cycles": 1})
PHYSICS = load_object_physics()
DOWN = [0.0, 0.0, -1.0]


class Reference(GraspSimulator):
    """The simulator's checks as they were before the fast path."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        import pybullet

        self.p.disconnect()
        self.p = bc.BulletClient(connection_mode=pybullet.DIRECT)  # binds the client id on every call

    def _step(self, n: int = 1) -> None:
        for _ in range(n):
            if self._torques:
                self.p.setJointMotorControlArray(self.grip, list(self._torques), self.p.TORQUE_CONTROL,
                                                 forces=list(self._torques.values()))
            self.p.stepSimulation()
            self.steps += 1
            self.t += self.protocol.time_step

    def _relative_object(self) -> np.ndarray:
        gp, go = self.gripper_pose()
        op, _ = self.object_pose()
        return Rotation.from_quat(go).inv().apply(op - gp)

    def _update_fingers(self, pts=None) -> None:  # noqa: ARG002 - queries its own, finger by finger
        under = self.model.kind != "parallel"
        fingers = (self.model.left, self.model.right)
        touching = [bool(self._contacts(set(f))) for f in fingers]
        for finger in fingers:
            prox = finger[0]
            if under and prox not in self._curling and self._contacts({prox}):
                self._curling.add(prox)
            if all(touching):
                self._gripping.add(prox)
                self._grip(finger, distal=under and prox in self._curling)
            elif prox in self._gripping:
                self._gripping.discard(prox)
                self._free(finger)

    def _close(self) -> None:
        pr, m = self.protocol, self.model
        n = max(self._steps_for(pr.close_time), 1)
        self._curling, self._gripping = set(), set()
        for finger in (m.left, m.right):
            self._free(finger)
        stall_needed, stalled = self._steps_for(0.1), 0
        for i in range(n):
            self._step()
            if i % 2:
                continue
            self._update_fingers()
            vels = [abs(self.p.getJointState(self.grip, j)[1]) for j in m.joints]
            stalled = stalled + 2 if max(vels) < 0.05 * self._finger_speed() else 0
            if i > stall_needed and stalled >= stall_needed:
                break
        self._step(self._steps_for(0.05))

    def _dropped(self, trial, since=None) -> bool:  # noqa: ARG002 - every check is check_every apart
        pr = self.protocol
        self._update_fingers()
        rel = self._relative_object()
        trial.slip = float(np.linalg.norm(rel - trial.closed_rel))
        if self._contacts():
            trial.lost_for = 0.0
        else:
            trial.lost_for += pr.check_every
        on_table = trial.phase != "lift" and bool(self.p.getContactPoints(self.body, self.table))
        return trial.slip > pr.drop_slip or on_table or trial.lost_for >= pr.lost_contact_time - 1e-9


def _mesh(tmp_path, name, mesh):
    mesh = mesh.copy()
    mesh.apply_translation([0, 0, -mesh.bounds[0][2]])
    path = tmp_path / f"{name}.obj"
    mesh.export(path)
    return SimObject(mesh=path, name=name)


@pytest.fixture(scope="module")
def shapes(tmp_path_factory):
    d = tmp_path_factory.mktemp("fast_path")
    return {"box": _mesh(d, "box", trimesh.creation.box([0.05, 0.05, 0.10])),
            "cylinder": _mesh(d, "cylinder", trimesh.creation.cylinder(radius=0.035, height=0.15, sections=48))}


def _records(cls, obj, gripper, grasps, physics=PHYSICS, protocol=PROTOCOL):
    with cls(obj, load_gripper(gripper), protocol, physics) as sim:
        out = [sim.run(g, i).to_json() for i, g in enumerate(grasps)]
    for r in out:
        r.pop("wall_time")
    return out


CASES = {  # (object, gripper, grasps): together every way a trial ends
    "parallel": ("box", "robotiq_2f85", [
        Grasp.from_axes([0, 0, 0.07], [1, 0, 0], DOWN, 0.05, 1.0),  # holds
        Grasp.from_axes([0, 0.085, 0.07], [1, 0, 0], DOWN, 0.05, 1.0),  # beside it: missed
        Grasp.from_axes([0, 0, 0.05], [1, 0, 0], [0, 0, 1.0], 0.05, 1.0),  # from below: collision
        Grasp.from_axes([0, 0.03, 0.09], [1, 0, 0], DOWN, 0.05, 1.0)]),  # the box's edge only
    "underactuated": ("cylinder", "lacquey_fetch", [
        Grasp.from_axes([0.02, 0, 0.075], [0, 1, 0], [1, 0, 0], 0.07, 1.0),
        Grasp.from_axes([0, 0, 0.12], [1, 0, 0], DOWN, 0.07, 1.0),
        Grasp.from_axes([0, 0.02, 0.14], [1, 0, 0], DOWN, 0.07, 1.0),
        Grasp.from_axes([0, 0.09, 0.075], [1, 0, 0], DOWN, 0.07, 1.0)]),  # beside it: missed
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_fast_path_gives_the_records_of_the_reference(shapes, case):
    obj, gripper, grasps = CASES[case]
    fast = _records(GraspSimulator, shapes[obj], gripper, grasps)
    ref = _records(Reference, shapes[obj], gripper, grasps)
    assert fast == ref
    assert any(r["success"] for r in fast) and any(not r["success"] for r in fast)


def test_fast_path_matches_on_a_slippery_object_that_drops(shapes):
    # low friction and 2 kg: held, dropped in the shakes, dropped in the hold (the slip and
    # lost-contact checks at work)
    physics = PHYSICS.model_copy(update={"lateral_friction": 0.1, "mass": 2.0})
    grasps = [Grasp.from_axes([0, 0, 0.07], [1, 0, 0], DOWN, 0.05, 1.0),
              Grasp.from_axes([0, 0.03, 0.09], [1, 0, 0], DOWN, 0.05, 1.0),
              Grasp.from_axes([0, 0, 0.095], [1, 0, 0], DOWN, 0.05, 1.0)]
    fast = _records(GraspSimulator, shapes["box"], "robotiq_2f85", grasps, physics)
    assert fast == _records(Reference, shapes["box"], "robotiq_2f85", grasps, physics)
    assert {r["phase"] for r in fast} == {"end", "shake", "hold"}, fast


def test_a_trial_does_not_depend_on_the_trials_before_it(shapes):
    obj, gripper, grasps = CASES["parallel"]
    alone = _records(GraspSimulator, shapes[obj], gripper, grasps[:1])
    after = _records(GraspSimulator, shapes[obj], gripper, grasps[1:] + grasps[:1])
    after[-1]["index"] = 0
    assert after[-1] == alone[0]


def test_unrotate_is_the_inverse_rotation():
    rng = np.random.default_rng(0)
    for _ in range(50):
        q, v = Rotation.random(random_state=rng).as_quat(), rng.normal(size=3)
        np.testing.assert_allclose(_unrotate(q, v), Rotation.from_quat(q).inv().apply(v), atol=1e-15)
        np.testing.assert_allclose(_unrotate(2.0 * q, v), Rotation.from_quat(q).inv().apply(v), atol=1e-15)


def test_opt_in_speed_options_are_off_by_default_and_reach_the_trial(shapes):
    from grasptool.errors import ConfigError
    from grasptool.sim.protocol import Protocol

    assert PROTOCOL.hold_check_every is None and PROTOCOL.engine_parameters == {}
    obj, gripper, grasps = CASES["parallel"]
    class Counting(GraspSimulator):
        checks: dict = {}

        def _dropped(self, trial, since=None):
            Counting.checks[trial.phase] = Counting.checks.get(trial.phase, 0) + 1
            return super()._dropped(trial, since)

    default = _records(Counting, shapes[obj], gripper, grasps[:1])
    fine, Counting.checks = Counting.checks, {}
    coarse = _records(Counting, shapes[obj], gripper, grasps[:1],
                      protocol=PROTOCOL.model_copy(update={"hold_check_every": 0.5}))
    assert coarse[0]["success"] and coarse[0]["sim_time"] == default[0]["sim_time"]  # the same steps, held
    assert fine["hold"] == 40 and Counting.checks["hold"] == 4  # a 2 s hold checked every 0.05 s / 0.5 s
    assert Counting.checks["lift"] == fine["lift"] and Counting.checks["shake"] == fine["shake"]
    loose = PROTOCOL.model_copy(update={"engine_parameters": {"solverResidualThreshold": 1e-2}})
    assert _records(GraspSimulator, shapes[obj], gripper, grasps[:1], protocol=loose) != default
    with pytest.raises(ConfigError, match="numSubSteps"):
        load_protocol(overrides={"engine_parameters": {"numSubSteps": 4}})
    assert Protocol(engine_parameters={"enableConeFriction": 0.0}).engine_keywords() == {"enableConeFriction": 0}
