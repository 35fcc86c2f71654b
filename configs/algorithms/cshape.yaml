# C-shape configuration-space grasping (thesis chapter 6.2). Units: metres, degrees where named.
# The C-shape itself (w, r1, r2) comes from the gripper config, see docs/cshape.md.

# Search order. "first": normals in a seeded random order until one yields a grasp (the
# thesis's search); "best": every normal, all passing candidates ranked by force balance.
mode: first
# Order of the passing candidates. "sigma": force balance σ, then side variance (the thesis's
# criteria). "gravity" (not in the thesis): the grasp whose closing line passes closest to the
# object's centre (visible + manmade points) first, so the object does not swing out of a
# pinch under its own weight; σ still has to pass max_sigma. "gravity-sigma" (not in the thesis):
# the gravity_shortlist most central candidates first, by σ; then the rest by the gravity lever
# (the cshape-best row of `grasptool evaluate`; docs/cshape.md gives the measurements).
# "learned" (not in the thesis): the model's shortlist of most central candidates ordered by a
# logistic model of "this grasp holds", trained on simulated lift-and-hold trials (make
# train-cshape-ranker); needs the table, without one it is the gravity order.
rank: sigma
# rank gravity-sigma only: how many of the most central candidates are re-ordered by σ.
gravity_shortlist: 5
# rank learned only: the model JSON (null = configs/models/cshape_ranker.json; its shortlist is
# part of the model).
learned_model: null
# Grasps written to the JSON (best first).
top_k: 5
# Seed of the random normal order (and of RANSAC in the table search).
seed: 0
# δ: incremental angle of the C-shape axis about the normal (step 4). Angles 0, δ, 2δ, ... < 180°
# (the C is symmetric under a half turn), the first along the local principal axis.
delta_deg: 15.0
# Neighbours of the local PCA that gives each normal (Eq 6.5).
normal_k: 16
# Neighbours of the wider local PCA whose main axis is the first C-shape axis.
axis_k: 64
# Voxel of the down-sampled point set Ω_d whose nearest cloud points carry the normals (step 3).
normal_voxel: 0.02
# Stop after this many normals (null = all of them).
max_normals: null
# Voxel of the object points used by the collision test (0 = every point).
collision_voxel: 0.004
# Voxel of the object points used for width, grasp sides and force balance (0 = every point).
geometry_voxel: 0.0
# Fewest object points inside the C for a grasp.
min_enclosed: 8
# Opening needed = object extent along the closing direction + this (capped at max_opening).
width_margin: 0.004
# A grasp side (steps 7-8) = enclosed points within this distance of the extreme along closing.
side_band: 0.004
# Fewest points on each grasp side to fit its line.
min_side_points: 3
# Step 7: largest mean distance of the side points to their fitted line (the thesis sums the
# distances; the mean does not grow with the point density).
variance_threshold: 0.004
# Step 8: largest accepted force-balance angle σ = |atan kθ| + |atan kξ| (radians). The thesis's
# final grasps stay within 0.326 rad (section 7.1); 0.35 rejects clearly unbalanced sides.
max_sigma: 0.35
# The grasp depth is at the contacts: the points within this distance of each side's extreme
# (at least three per side); see docs/cshape.md for sides that run back out of sight.
contact_band: 0.0005
# ... and at least this far behind the object's front (inside the sensor noise).
min_grasp_depth: 0.003
# A cross-section is round when a circle fits its enclosed points within this mean distance:
# the grasp then goes through the circle's centre and opens to its diameter.
round_tolerance: 0.0015
# Also require the gripper's palm/finger boxes at the emitted pose to hold no cloud or manmade
# point and to stay above the table (the C models the fingers, not the palm).
check_gripper_boxes: true
# ... and, coming in along the approach from this far back (the pre-grasp of `grasptool
# execute`), the boxes must stay above the table the whole way (not in the thesis).
approach_distance: 0.10
# all_candidates = every passing candidate in "grasps", ranked, not only top_k (as in pca and
# boundary). include_rejected = also list every tested C-shape with the reason it was rejected
# ("ok" for the passing ones) under extra.tested_candidates.
all_candidates: false
include_rejected: false

# The manmade unseen part (step 4, Eq 6.8): camera rays through the boundary points extended
# behind the object.
unseen:
  enabled: true
  # Pixel size of the occupancy image the boundary is found on, in metres at the cloud's depth.
  pixel: 0.004
  # How far the rays are extended (null = the largest extent of the cloud, capped by max_depth).
  depth: null
  max_depth: 0.2
  # Spacing of the manmade points along each ray (well below the finger thickness and width).
  step: 0.008

# The support plane: no C-shape or gripper box may go below it.
table:
  # auto: RANSAC plane near `up` with the object above it (its points are dropped), else, for
  # world-frame clouds, a plane normal to `up` through the object's lowest point;
  # plane: `plane` below; none: no table.
  mode: auto
  # [a, b, c, d] with a*x + b*y + c*z + d = 0 in the cloud frame (mode: plane).
  plane: null
  # Table normal in the cloud frame (null: any plane direction; no lowest-point fallback).
  up: [0.0, 0.0, 1.0]
  # RANSAC planes tilted more than this from `up` are not the table.
  max_tilt_deg: 25.0
  ransac_threshold: 0.005
  ransac_iterations: 300
  # A plane holding fewer of the points is not a table.
  min_inlier_fraction: 0.15
  # Assume a support through the lowest point when no table is seen (world frames only).
  support_fallback: true
  # Least height above the table of any part of the C-shape or the gripper.
  clearance: 0.003
