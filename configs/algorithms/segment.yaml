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
cluster:
  enabled: true
  tolerance: 0.015         # m: max gap inside one object
  min_points: 30
  max_points: null
select: largest            # largest | nearest | all
seed: 0
