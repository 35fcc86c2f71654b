# Pre-processing (thesis 3.2.2, step 1). Every key can also be set on the command line.
distance_filter:
  enabled: true
  center: viewpoint        # viewpoint | origin: where distances are measured from
  min_distance: 0.0        # m
  max_distance: 2.0        # m: points farther away are out of the arm's reach
  box: null                # optional pass-through box [[xmin,ymin,zmin],[xmax,ymax,zmax]]
voxel_size: 0.004          # m; 0 disables down-sampling
table:
  enabled: true
  distance_threshold: 0.004  # m: RANSAC inlier distance (about 2 sigma of Kinect noise at 0.8 m)
  iterations: 400
  normal_hint: null        # e.g. [0, 0, 1] for world-frame clouds with z up; null = largest plane
  max_tilt_deg: 25.0       # planes tilted more than this from normal_hint are ignored
  min_inlier_fraction: 0.05
  remove_below: true       # also drop points on the far side of the table
  score_points: 4000       # points used to score RANSAC hypotheses (winner refitted on all)
# How the points above the table are split into objects:
#   euclidean       the thesis's Euclidean clustering (merges whatever touches)
#   region_growing  normal-smoothness region growing (splits at creases, so boxes fall into faces)
#   lccp            locally convex connected patches over supervoxels (Stein et al. 2014):
#                   cuts along concave creases, keeps touching and stacked objects apart
# The default is lccp: on the 45 real mOSD learn scenes it isolates 93 % of the labelled objects
# against Euclidean's 67 %. It also cuts non-convex objects at their concave joints (a mug's
# handle, a drill's grip: 9 of the 24 bundled single objects); `grasptool grasp` keeps every
# grasp clear of the other parts. For one object alone on a table, euclidean keeps it whole.
# See results/tables/segment_real.md and docs/segment.md.
method: lccp
cluster:                   # groups outside [min_points, max_points] are dropped (every method)
  enabled: true
  tolerance: 0.015         # m: max gap inside one object
  min_points: 30
  max_points: null
region_growing:
  normal_neighbours: 16    # k of the normal estimation
  neighbours: 12           # k nearest points a point can join
  link_radius: 0.008       # m: farther neighbours are not linked
  smoothness_deg: 8.0      # largest normal angle inside a region
  curvature_threshold: 0.04  # points above it join a region but do not grow it
lccp:
  normal_neighbours: 16    # k of the normal estimation
  seed_resolution: 0.025   # m: supervoxel seed spacing (about the patch size)
  normal_weight: 1.0       # normal term against space when points join supervoxels
  iterations: 3            # supervoxel assignment rounds
  link_radius: 0.008       # m: points this close are surface neighbours
  min_shared: 3            # neighbouring point pairs that make two patches adjacent
  concavity_tolerance_deg: 30.0  # concave edges flatter than this still join (10 split noisy far
                                 # cylinders; 20 and 30 isolate the same real objects, 30 cuts 9
                                 # bundled single objects where 20 cut 12; 40 loses 2 real ones)
  sanity_criterion: true   # reject "convex" edges of patches that only meet at a step
  min_segment_points: 40   # smaller segments join the neighbour they share most boundary with
select: largest            # largest | nearest | all
seed: 0
