# Random antipodal sampler: the baseline of `grasptool evaluate`. Lengths in metres.
# Samples point pairs of the cloud whose normals are roughly opposite and roughly along the
# line joining them, within the gripper's opening, then a random approach about that line.
seed: 0                      # same cloud + config + seed = same grasps
n_pairs: 50000               # random point pairs drawn
max_angle_deg: 40.0          # largest angle between a normal and the line joining the pair: the friction cone of
                             # the simulated contact (mu = 0.8 x 1.0 -> atan 0.8 = 38.7 deg). At 20-30 deg a
                             # single-view cloud of a box or cylinder has no pair at all (measured on the corpus)
normal_k: 16                 # neighbours for normals when the cloud has none
approach_samples: 4          # random approaches tried about each pair's closing line
clearance: 0.005             # opening kept beyond the pair's distance (m)
from_viewpoint: true         # only approaches coming from the sensor's side (the side that was seen)
check_collision: true        # drop grasps whose fingers or palm (fully open) contain cloud points
n_grasps: 20                 # grasps returned, best antipodal score first
table_plane: null            # [a, b, c, d] of the table (normal up) when known: no gripper box below it
approach_distance: 0.10      # m: the gripper must clear the table from this far back along the approach
