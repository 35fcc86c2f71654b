"""What `execute --log/--video` records while the trials run: object and gripper link poses as
Foxglove FrameTransforms plus their shapes (MCAP), and frames of pybullet's software renderer
(MP4 through imageio-ffmpeg)."""

from __future__ import annotations

import contextlib

import numpy as np

from grasptool.errors import InputError
from grasptool.grasp_types import Box
from grasptool.io import mcaplog as ml
from grasptool.io.atomic import atomic_path
from grasptool.sim.objects import mesh_pose


class Recorder:
    FPS = 20

    def __init__(self, log_path=None, video_path=None, gripper=None, size=(480, 360)):
        self.period = 1.0 / self.FPS
        self._stack = contextlib.ExitStack()
        self.log = None
        self.video = None
        self.size = size
        self._offset = 0.0  # trial times are laid end to end on one time line
        self._last = -1.0
        self._started = False
        if video_path:
            try:
                import imageio_ffmpeg
            except ImportError:
                raise InputError("--video needs imageio-ffmpeg (pip install 'grasptool[video]')") from None
            tmp = self._stack.enter_context(atomic_path(video_path))
            self.video = imageio_ffmpeg.write_frames(str(tmp), size, fps=self.FPS, macro_block_size=8,
                                                     output_params=["-f", "mp4"])
            self.video.send(None)
        if log_path:
            from grasptool.io.mcaplog import McapLog

            self.log = self._stack.enter_context(McapLog(log_path))

    def frame(self, sim, t: float) -> None:
        if t < self._last:  # a new trial restarted the clock
            self._offset += self._last + self.period
        if not self._started or t < self._last:
            self._started = True
            self._shapes(sim, self._offset + t)
        self._last = t
        now = self._offset + t
        if self.log is not None:
            p = sim.p
            mp, mq = mesh_pose(p, sim.body, sim.mesh)  # the frame the shape is drawn in
            self.log.transform("world", "object", mp, mq, t=now)
            gp, gq = p.getBasePositionAndOrientation(sim.grip)
            self.log.transform("world", "gripper/palm", gp, gq, t=now)
            for j in sim.model.joints:
                st = p.getLinkState(sim.grip, j, computeForwardKinematics=True)
                self.log.transform("world", f"gripper/link{j}", st[4], st[5], t=now)
        if self.video is not None:
            self.video.send(self._render(sim))

    def _shapes(self, sim, now: float) -> None:
        if self.log is None:
            return
        import trimesh


        mesh = trimesh.load(sim.mesh.visual_file, force="mesh")
        ents = [ml.entity("object", ml.mesh(mesh.vertices, mesh.faces, rgba=(0.2, 0.5, 0.8, 1.0)),
                          frame="object", t=now)]
        for link, center, size in sim.model.boxes:
            frame = "gripper/palm" if link == -1 else f"gripper/link{link}"
            ents.append(ml.entity(f"gripper_{link}", _cube(center, size), frame=frame, t=now))
        self.log.scene("/scene", ents, t=now)

    def _render(self, sim) -> bytes:
        p = sim.p
        w, h = self.size
        target = sim.obj.position + np.array([0.0, 0.0, 0.1])
        view = p.computeViewMatrixFromYawPitchRoll(target.tolist(), 0.7, 45.0, -25.0, 0.0, 2)
        proj = p.computeProjectionMatrixFOV(50.0, w / h, 0.05, 5.0)
        img = p.getCameraImage(w, h, view, proj, renderer=p.ER_TINY_RENDERER)[2]
        return np.ascontiguousarray(np.asarray(img, np.uint8).reshape(h, w, 4)[:, :, :3]).tobytes()

    def finish(self) -> None:
        if self.video is not None:
            self.video.close()
        self._stack.close()



def _cube(center, size):
    return ml.box(Box(np.asarray(center, float), np.eye(3), np.asarray(size, float) / 2), rgba=(0.8, 0.5, 0.2, 1.0))
