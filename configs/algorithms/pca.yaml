# PCA-frame grasping (thesis chapter 3). Lengths in metres, angles in radians unless named _deg.

# Δy of Eq 3.4: distance between neighbouring scan lines along the principal axis.
scan_step: 0.002
# shapely concave-hull ratio for the outline of the XOY projection (1 = convex hull, smaller = tighter).
hull_ratio: 0.3
# Row/column bin used to pick the outline points (per-bin extremes) before the hull is computed.
hull_cell: 0.002
# Points within this distance inside the leftmost/rightmost crossing are the grasp-side points (Z1, Z2).
side_tol: 0.004
# Length of a grasp band along the principal axis; null = the gripper's finger width.
band_width: null
# Fraction of a band's scan lines that must cross the object (so the finger lies on it fully).
min_band_fill: 0.8
# Free space kept on each side of the object when the fingers open: the grasp range is
# max_opening - 2 * clearance. Also kept between the palm and the object's front. A grasp's
# width (the opening it needs) is the object's width plus one clearance.
clearance: 0.003
# Zdif_max of step 7: candidates with |Z1 - Z2| at or above it are dropped.
zdif_max: 0.005
# Largest angle between the two fitted grasp sides (step 6); wider candidates would squeeze the object out.
max_xoy_angle: 0.9
# Largest RMS residual of a grasp side's line fit: a side that is not straight within the band
# (the end of an object, a corner) touches the finger at a point, not along a line.
max_side_rms: 0.0015
# An outline edge counts as a grasp side only if |dx/dy| <= this (1 = 45° from the principal
# axis); flatter edges are the object's ends, where the finger would slip.
max_side_slope: 1.0
# XOY angles closer than this rank equal; among them the band nearest the centroid wins.
angle_tie: 0.005
# Fingertips go this far past the depth of the widest section seen (the band's outermost
# points, which a real sensor sees in front of the true outline), but not past half the
# object's width behind its front, and capped so the palm stays off the object.
grasp_depth: 0.015
# Number of grasps written (every accepted candidate with --all-candidates).
max_grasps: 10
# Fewer points than this: no principal axis, no grasp.
min_points: 20
# Ours, off by default (docs/pca.md, "Upward views"): with a table known, when no grasp in the
# camera's object frame survives the table check, scan the same points in virtual object frames
# turned about the principal axis from the camera towards overhead (3.5's virtual viewpoints,
# Eq 3.8, on one view), upward_step_deg apart; the smallest turn that keeps a grasp wins.
upward_views: false
upward_step_deg: 10.0
# Seed of the RANSAC main-plane fit of the camera move.
seed: 0

# Two cameras (3.5): virtual viewpoints between the hand and the head camera.
two_camera:
  # Δθ between neighbouring virtual viewpoints, degrees.
  step_deg: 10.0
  # Upper bound on the number of virtual viewpoints.
  max_viewpoints: 73

# Exceptional case (3.2.3): the camera move when no grasp is found.
exception:
  # Compute the camera move (written to the JSON as extra.camera_move).
  enabled: true
  # How many moves are re-scanned and searched when a renderer of the object is available.
  max_moves: 1
  # Inlier distance of the main-plane RANSAC fit.
  plane_tol: 0.004
  # RANSAC hypotheses for the main plane.
  ransac_iterations: 100
