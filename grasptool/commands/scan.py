"""`grasptool scan`: render a mesh standing on a table into a partial cloud + ground-truth sidecar."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from grasptool import io, perception  # lazy packages: their modules load when first used, not at --help
from grasptool.commands.common import parse_vector
from grasptool.config import load_model
from grasptool.errors import InputError

CLOUD_OUT = (".pcd", ".ply", ".npy")


def _numbers(text: str, name: str, counts: tuple[int, ...]) -> np.ndarray:
    try:
        vals = np.array([float(v) for v in text.replace(" ", "").split(",") if v != ""])
    except ValueError:
        raise click.BadParameter(f"{name} must be comma-separated numbers, got {text!r}") from None
    if len(vals) not in counts or not np.isfinite(vals).all():
        raise click.BadParameter(f"{name} takes {' or '.join(map(str, counts))} finite numbers, got {text!r}")
    return vals


def _object_pose(text: str) -> np.ndarray:
    """x,y,z | x,y,z,yaw_deg | x,y,z,qx,qy,qz,qw -> 4x4 mesh -> world."""
    # here, not at the top: scipy.spatial takes half a second to import, which --help need not pay
    # (a lazy_loader proxy of a subpackage would import its parent package at once)
    from scipy.spatial.transform import Rotation

    v = _numbers(text, "--object-pose", (3, 4, 7))
    T = np.eye(4)
    T[:3, 3] = v[:3]
    if len(v) == 4:
        T[:3, :3] = Rotation.from_euler("z", v[3], degrees=True).as_matrix()
    elif len(v) == 7:
        if np.linalg.norm(v[3:]) < 1e-9:
            raise click.BadParameter("--object-pose quaternion is zero")
        T[:3, :3] = Rotation.from_quat(v[3:]).as_matrix()
    return T


@click.command("scan")
@click.argument("mesh", type=click.Path(dir_okay=True, path_type=Path))
@click.option("-o", "--output", required=True, type=click.Path(path_type=Path),
              help="Output cloud (.pcd, .ply or .npy); the sidecar <stem>.gt.json goes beside it.")
@click.option("--camera", default=None,
              help="Camera config: kinect (default), kinect_qvga, xtion, xtion_qvga or a YAML path.")
@click.option("--pose", "pose", default=None, metavar="X,Y,Z | 16 NUMBERS",
              help="Camera position (looking at the object), or a row-major 4x4 camera->world matrix.")
@click.option("--look-from", default=None, metavar="X,Y,Z", help="Camera position (world frame, table top z = 0).")
@click.option("--look-at", default=None, metavar="X,Y,Z", help="Point the camera looks at (default: the object's centre).")
@click.option("--up", default="0,0,1", show_default=True, metavar="X,Y,Z", help="World direction shown as image up.")
@click.option("--distance", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Without a pose: camera distance from the object's centre (m, default 0.8).")
@click.option("--azimuth", type=float, default=None, help="Without a pose: azimuth (deg about +z from +x, default 180).")
@click.option("--elevation", type=click.FloatRange(-89, 89), default=None,
              help="Without a pose: elevation above the table (deg, default 35).")
@click.option("--table/--no-table", default=True, show_default=True, help="Stand the object on a table.")
@click.option("--table-size", default="0.6,0.5", show_default=True, metavar="X,Y", help="Table top size (m).")
@click.option("--two-camera", is_flag=True, help="Head + hand cameras (thesis Fig 3.17); writes the merged cloud.")
@click.option("--rig", "rig_path", default=None, type=click.Path(path_type=Path),
              help="YAML with head/hand views for --two-camera (as the rig: section of configs/corpus.yaml).")
@click.option("--each", is_flag=True, help="With --two-camera also write <stem>_head and <stem>_hand clouds.")
@click.option("--noise/--no-noise", default=True, show_default=True,
              help="Sensor noise and dropout; --no-noise is an ideal depth camera.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the sensor noise.")
@click.option("--object-pose", default=None, metavar="X,Y,Z[,YAW | ,QX,QY,QZ,QW]",
              help="Mesh -> world pose (default: standing on the table at the origin).")
@click.option("--yaw", type=float, default=0.0, show_default=True, help="Turn of the object on the table (deg).")
@click.option("--mesh-scale", type=click.FloatRange(min=0, min_open=True), default=1.0, show_default=True,
              help="Unit conversion of the mesh (0.001 for millimetres).")
@click.option("--name", default=None, help="Object name in the sidecar (default: the mesh file's stem).")
@click.option("--voxel", type=click.FloatRange(min=0), default=0.0, show_default=True,
              help="Keep one measured point per voxel of this size (m); 0 keeps every pixel.")
@click.option("--encoding", type=click.Choice(["ascii", "binary", "binary_compressed"]), default=None,
              help="PCD data encoding (default binary).")
def scan(mesh, output, camera, pose, look_from, look_at, up, distance, azimuth, elevation, table, table_size,
         two_camera, rig_path, each, noise, seed, object_pose, yaw, mesh_scale, name, voxel, encoding):
    """Render MESH (OBJ/STL/PLY) with a virtual depth camera into a world-frame cloud.

    The table top is the plane z = 0; the cloud's viewpoint is the camera position. The sidecar
    holds the object's mesh path and pose, the camera(s) and which points are object or table."""
    sc = perception.scan
    if output.suffix.lower() not in CLOUD_OUT:
        raise InputError(f"{output}: output format must be one of {', '.join(CLOUD_OUT)}")
    if pose is not None and look_from is not None:
        raise click.UsageError("give either --pose or --look-from, not both")
    single_view = {"--camera": camera, "--pose": pose, "--look-from": look_from, "--look-at": look_at,
                   "--distance": distance, "--azimuth": azimuth, "--elevation": elevation}
    given = [k for k, v in single_view.items() if v is not None]
    if two_camera and given:
        raise click.UsageError(f"--two-camera takes its cameras and poses from the rig (--rig); drop {', '.join(given)}")
    orbit = [k for k in ("--distance", "--azimuth", "--elevation") if single_view[k] is not None]
    if orbit and (pose is not None or look_from is not None):
        raise click.UsageError(f"{', '.join(orbit)} place the camera only when no --pose/--look-from is given")
    if (each or rig_path) and not two_camera:
        raise click.UsageError("--each and --rig go with --two-camera")

    tbl = None
    if table:
        size = parse_vector(table_size, 2, "--table-size")
        if (size <= 0).any():
            raise click.BadParameter("--table-size must be positive")
        tbl = sc.Table(size=tuple(size))
    m = io.meshes.load_mesh(mesh, scale=mesh_scale)
    T = _object_pose(object_pose) if object_pose else sc.place_on_table(m, yaw_deg=yaw)
    obj = [sc.SceneObject(name or mesh.stem, m, T, mesh_path=mesh, mesh_scale=mesh_scale)]

    if two_camera:
        rig = load_model(sc.Rig, rig_path) if rig_path else sc.Rig()
        result = sc.render_two_camera(obj, rig, table=tbl, noise=noise, seed=seed)
        outputs = [(output, result.merged)]
        if each:
            stem = output.with_suffix("")
            outputs += [(Path(f"{stem}_head{output.suffix}"), result.head), (Path(f"{stem}_hand{output.suffix}"), result.hand)]
    else:
        cam = sc.load_camera(camera or "kinect")
        target = parse_vector(look_at, 3, "--look-at") if look_at else sc.scene_center(obj)
        if pose is not None:
            vals = _numbers(pose, "--pose", (3, 16))
            cam_pose = sc.look_at(vals, target, parse_vector(up, 3, "--up")) if len(vals) == 3 \
                else sc.CameraPose.from_matrix(vals.reshape(4, 4))
        elif look_from is not None:
            cam_pose = sc.look_at(parse_vector(look_from, 3, "--look-from"), target, parse_vector(up, 3, "--up"))
        else:
            cam_pose = sc.orbit_pose(target, distance or 0.8, 180.0 if azimuth is None else azimuth,
                                     35.0 if elevation is None else elevation)
        outputs = [(output, sc.render(obj, cam, cam_pose, table=tbl, noise=noise, seed=seed))]

    for path, s in outputs:
        s = s.subsample(voxel)
        side = sc.write_scan(path, s, encoding=encoding)
        n_obj = int((s.labels > 0).sum())
        click.echo(f"wrote {path} ({len(s)} points: {n_obj} object, {len(s) - n_obj} table) and {side}")
    return 0
