# Boundary grasping of flat objects (thesis chapter 4). Units: metres, radians.

# Oriented bounding box: "inertia" = axes from the moment of inertia (PCA), as the thesis's OBB;
# "minimal" = open3d's minimal-volume box (slower, ~15 ms). The main plane is the box face
# spanned by its two largest extents; the approach is along its normal, away from the sensor.
obb: inertia

# Main plane: "obb" = the thesis's, the box face above; "table" = the table plane when
# table_plane is known (the approach straight down; the boundary-top row and auto use it).
main_plane: obb

# Concave hull of the projected cloud (shapely): ratio 1 = convex hull, smaller = tighter.
hull_ratio: 0.2
# The projected points are averaged on a square grid before the hull: cell size, grown so that
# at most hull_max_points cells remain (the hull's cost grows with its input).
hull_cell: 0.003
hull_max_points: 1000

# The ordered hull is resampled every boundary_spacing (capped at step_radius / 3): these are
# the boundary points the step search, the variance and the operability test use.
boundary_spacing: 0.002

# r of Eq 4.1: distance between consecutive step points (start points of finger candidates).
step_radius: 0.01

# w_f: finger width used to find each finger candidate's end point; null = the gripper's
# finger_width.
finger_width: null

# δ and the number of δ steps of the ray-parity search for the inward grasping direction (C.3).
direction_step: 0.002
direction_max_steps: 25

# Force balance: largest angle γ_ij between one unit contact force and the reverse of the
# other (0 = they cancel exactly).
max_force_angle: 0.35

# Torque balance T_s: largest moment of the two unit contact forces about the grasp centre,
# i.e. the sideways offset of their lines of action (metres per newton of grip).
max_torque: 0.01

# Variance threshold on ν = Σ d_i (both grasp sides), d_i = distance of a boundary point under
# the finger to the finger's line. With boundary points every 2 mm and 3 cm fingers (about 30
# points on the two sides), 0.05 is a mean deviation of about 1.7 mm: straight and gently curved
# sides pass (a 3 cm finger on a 9 cm head), corners do not.
max_variance: 0.05

# Grasp range: the opening a grasp needs is the distance d between its two grasp sides plus
# width_clearance (the hull of grid-averaged points sits up to half a cell inside the true
# outline, and the fingers must not touch down on the edge); grasps needing more than the
# gripper's max_opening are removed. metrics.contact_width is d.
width_clearance: 0.006
# The JSON width (the opening on approach) is d + opening_extra, capped at max_opening: a single
# view misses the outline where the surface turns away from the sensor, so the true object is
# usually a little wider than d.
opening_extra: 0.02

# Operability (Eq 4.2): boundary points more than contact_margin beyond a grasp side, inside the
# finger's sweep (|x| <= w_h/2, up to the finger's outer face at full opening), are collisions.
contact_margin: 0.003

# Gravity centre for the gravity criterion: "polygon" = area centroid of the concave hull
# (uniform flat object, independent of the point density); "points" = mean of the projected points.
gravity_center: polygon

# Fingertip depth. top = nearest point between the fingers; far = deepest point in the bands
# where the fingers touch (contact_band inside each grasp side, width_clearance past it): a
# rounded part's visible surface ends at its outline, a box's seen side wall reaches its foot.
# The tips go grasp_depth_fraction of the way from top to far and stay tip_clearance above far
# (the table under a flat object); when the bands span less than min_visible_depth (sides seen
# straight on or lost at grazing angles; more than the depth noise spreads a flat face), the
# deepest visible point of the whole object is used as far. top and far are the 2nd and 98th
# percentiles, so single noisy points do not set them. The palm stays palm_clearance above
# every point under it.
grasp_depth_fraction: 1.0
contact_band: 0.005
tip_clearance: 0.003
min_visible_depth: 0.01
palm_clearance: 0.005
# In the table's plane (main_plane: table, the boundary-top row and auto) the object rests on the
# table and its unseen side reaches down to it: the tips go to table_tip_fraction of the object's
# height at the grasp above the table, the open tips (which lead the closed ones by the fingers'
# swing) at least table_tip_clearance above it (not in the thesis; docs/execute.md).
table_tip_fraction: 0.3
table_tip_clearance: 0.003

# Output: at most max_grasps, dropping near-copies (centres closer than dedupe_distance with
# nearly the same closing direction). all_candidates = every feasible pair, ranked, without
# de-duplication or cap. include_rejected = also list, under extra.rejected_candidates, every
# facing pair within the grasp range that failed a criterion, with the criterion (rejected_by).
max_grasps: 10
dedupe_distance: 0.01
all_candidates: false
include_rejected: false

# Fewer points than this: no grasp (status no_grasp).
min_points: 20

# The table [a, b, c, d] (a x + b y + c z + d = 0, normal up) when known, e.g. from `grasptool
# segment`: the open gripper must stay above it all the way in from approach_distance back along
# the approach (not in the thesis). null: no table check.
table_plane: null
approach_distance: 0.10
