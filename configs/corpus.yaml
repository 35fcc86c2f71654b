# The bundled corpus under clouds/, built by `python -m grasptool.corpus.build` (make clouds).
# Every cloud is rendered by the virtual depth camera (grasptool/perception/scan.py) from a mesh
# made by grasptool/corpus/objects.py and has a ground-truth sidecar <cloud>.gt.json.
seed: 0                 # base seed; a cloud's seed is derived from it and the object's name
noise: true             # sensor noise and dropout as in the camera configs
resolution: qvga        # qvga: cameras at 320x240 (keeps the committed corpus small);
                        # vga: full 640x480 Kinect/Xtion frames (about 4x the points)
voxel: 0.0              # m; > 0 keeps one measured point per voxel cell (0 = every pixel)
encoding: binary_compressed   # PCD data encoding of the written clouds (ascii | binary | binary_compressed)
table:
  size: [0.40, 0.30]    # m, table top extent (x, y) around the object (holds the 35 x 25 cm tray)
  thickness: 0.0        # 0 = the top face only (every table point on z = 0)
  center: [0.0, 0.0]
  top_z: 0.0
single:                 # the single-view camera (thesis ch. 3, 4, 6: one Kinect/Xtion view)
  name: camera
  camera: kinect        # camera config (the resolution suffix is added: kinect_qvga)
  distance: 0.75        # m from the object's bounding-box centre
  azimuth_deg: 180.0    # camera on the -x side, looking along +x
  elevation_deg: 40.0   # above the table plane
rig:                    # two-camera "head + hand" set-up (thesis section 3.5.1, Fig 3.17)
  head:
    name: head
    camera: kinect
    distance: 1.0
    azimuth_deg: 180.0
    elevation_deg: 45.0
  hand:
    name: hand
    camera: xtion
    distance: 0.65
    azimuth_deg: 270.0  # 90 degrees round from the head camera
    elevation_deg: 20.0
twocam_table: false     # the merged two-camera cloud without the table (thesis Fig 3.18 g)
# Objects built by --quick (a fast subset for tests).
quick_objects: [golden_box, golden_cylinder, spray_bottle, mug]
# Every object of grasptool/corpus/objects.py, with its turn about z on the table (degrees).
objects:
  spray_bottle: {yaw_deg: 60.0}
  mug: {yaw_deg: 210.0}           # handle towards both the head and the hand camera
  water_bottle: {yaw_deg: 0.0}
  oatmeal_box: {yaw_deg: 0.0}
  vase: {yaw_deg: 0.0}
  shampoo_bottle: {yaw_deg: 30.0}
  table_tennis_racket: {yaw_deg: 60.0}
  milk_carton: {yaw_deg: 30.0}
  wine_glass: {yaw_deg: 0.0}
  teddy_bear: {yaw_deg: -60.0}    # facing the single-view camera, a little turned
  pistol: {yaw_deg: 20.0}
  electric_drill: {yaw_deg: 70.0}
  telephone_handset: {yaw_deg: 70.0}
  kinect: {yaw_deg: 80.0}
  plate: {yaw_deg: 0.0}
  book: {yaw_deg: 20.0}
  tray: {yaw_deg: 0.0}
  l_plate: {yaw_deg: 30.0}
  torus: {yaw_deg: 0.0}
  u_part: {yaw_deg: 90.0}         # the U profile faces the single-view camera
  golden_cylinder: {yaw_deg: 0.0}
  golden_box: {yaw_deg: 30.0}
  golden_sphere: {yaw_deg: 0.0}
  golden_plate: {yaw_deg: 30.0}
