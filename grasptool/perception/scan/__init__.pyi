from . import camera, files, renderer, scans, tabletop
from .camera import (CameraModel, CameraPose, DepthNoise, Dropout, Quantization, Rig, View, load_camera, look_at,
                     orbit_pose)
from .files import SidecarScene, load_sidecar, scene_from_sidecar, sidecar_path, write_scan
from .renderer import render, render_two_camera, render_view
from .scans import CameraView, Scan, TwoCameraScan, merge_scans
from .tabletop import SceneObject, Table, place_on_table, scene_center
