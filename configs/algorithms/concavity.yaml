# Concavity grasping (thesis chapter 5): grasptool concavity --config configs/algorithms/concavity.yaml
# Lengths in metres, angles in degrees. Every key is optional; these are the defaults.
seed: 0                      # seeds the free-space sample jitter (same input + config + seed = same output)
max_grasps: 10               # grasps written: the best of each concavity first, then the rest by force balance
analysis_threads: 2          # concavities analysed at once on threads (1 = one after the other; the grasps are the same)

mesh:                        # 5.2.1: meshed model from the full cloud (skipped with --mesh)
  method: poisson            # poisson (watertight; needs normals, estimated when the cloud has none) | ball_pivoting
  voxel: 0.004               # cloud downsampled to one point per voxel before meshing; 0 = all points
  poisson_depth: 6           # octree depth of the Poisson solve (6: 64^3 cells over the object)
  poisson_linear_fit: false  # iso-surface vertices by a linear fit: 3-7 % less CPU end to end, but another mesh (the mug loses a grasp)
  density_quantile: 0.0      # drop Poisson vertices below this density quantile (0 = keep the closed surface)
  bpa_radii: [1.5, 3.0]      # ball pivoting radii as multiples of the median point spacing
  normal_k: 20               # neighbours for normal estimation when the cloud has no normals
  decimate: cluster          # cluster (vertices merged per voxel: well-shaped triangles TetGen recovers fast) | quadric | none
  cluster_voxel: 0.005       # vertex clustering voxel
  target_vertices: 3000      # quadric decimation: about this many vertices

free_space:                  # 5.2.1: the space between the mesh and its convex hull
  method: tetgen             # tetgen (constrained Delaunay, the thesis's) | delaunay (unconstrained, tets classified by inside test)
  tetgen_switches: pYQO0     # p: PLC, Y: keep the surface triangles, Q: quiet (the inside is found by ray parity), O0: no mesh improvement (as accurate on the torus and jar, about half of TetGen's time)
  hull_margin: 0.003         # the "proper outer" hull is pushed out this far (keeps its faces off the mesh's)
  hull_max_edge: 0.03        # hull triangles subdivided to this edge length (distances start on the whole hull)
  sample_spacing: 0.008      # extra free-space nodes on a jittered grid (smaller = more accurate, slower); 0 = none
  max_sweeps: 300            # cap on the eikonal relaxation sweeps after Dijkstra

regions:                     # 5.2.2 - 5.2.4
  min_concavity: 0.008       # a salient point is at least this concave; below it everywhere: "no salient concavity"
  salient_fraction: 0.5      # ... and at least this fraction of its own pocket's deepest value
  cluster_tolerance: 0.008   # Euclidean cluster distance
  cluster_voxel: 0.0025      # clusters link one point per voxel of this size (0 = every point)
  min_normal_dot: 0.3        # neighbours link only if their normals agree this much (two faces of a thin wall stay apart)
  min_points: 30             # smallest concavity kept
  max_regions: 8             # concavities analysed, most concave first
  enlarged_fraction: 0.5     # enlarged cloud: the connected surface at least this x the region's threshold
  enlarged_radius: null      # ... within this of the concavity (null = the gripper's max opening)
  enlarged_voxel: 0.004      # enlarged cloud downsampled to this voxel (Fig 5.8 b)
  hull_ratio: 0.3            # shapely concave_hull ratio of both 2-D hulls (1 = convex)
  d_threshold: 0.006         # Eq 5.1: a concavity hull point within this of the enlarged hull is a boundary point

candidates:                  # 5.2.5
  step: 0.01                 # step length r along the ordered boundary (Eq 5.2 / 5.3)
  hand_width_fraction: 0.8   # chord length = this x the gripper's max opening
  planes: [xy, xz, yz]       # OBB planes tried in turn (5.2.3: XOY, i.e. through the front/back faces, first); the next only when none gives a grasp
  approaches: [in_plane, front, back]  # in_plane: the chord's middle perpendicular (Fig 5.16); front/back: through the OBB's faces (5.2.3)
  depth_step: 0.0075         # fingertip depths tried every this along the approach ...
  advance: 0.02              # ... from this beyond the chord / concavity plane ...
  max_retreat: 0.15          # ... back to the object's near side, at most this far
  max_step_points: 60        # cap on step points per concavity

quality:                     # 5.2.6: manipulability (collision) and force balance
  collision_margin: 0.002    # clearance kept around the open gripper's palm and fingers
  check_voxel: 0.0025        # cloud voxelised to this for the collision checks
  screen_voxel: 0.008        # all poses are first screened on this coarser voxel grid (0 = off)
  line_band: 0.003           # contacts: points within this of the fingertips' closing line
  side_strip: 0.002          # grasp sides sampled in strips this wide across the finger pads
  min_points_between: 15     # points between the fingers for a grasp
  max_beta_deg: 25.0         # force balance: reject when the two side lines differ by more than this
  friction_mu: 0.4           # contact normals (the mesh's, where the closing line hits it) within atan(mu) of the closing line
  contact_radius: 0.004      # a contact's normal is that of the nearest cloud point within this
  clearance: 0.01            # grasp width = contact distance + this
  support_z: null            # table height in the cloud's frame: grippers may not reach below it (null = free-floating object)
  support_plane: null        # the table as a plane [a, b, c, d] (normal up), from the scene context; wins over support_z
  approach_distance: 0.10    # pre-grasp distance checked against the table along the approach

views:                       # full cloud of a mesh from virtual cameras (grasptool concavity MESH --fuse-views)
  camera: kinect_qvga        # camera model of configs/cameras/
  distance: 0.6              # camera distance from the object's centre
  azimuths_deg: [0, 60, 120, 180, 240, 300]  # a ring of cameras at each elevation ...
  elevations_deg: [-35, 20, 60]              # ... below, beside and above the object (no table)
  top: true                  # one more camera straight above (sees into a mug)
  noise: false               # sensor noise and dropout of the camera model
  voxel: 0.002               # merged cloud de-duplicated to one point per voxel
  normal_k: 16               # neighbours for the normals (oriented towards each point's camera)
