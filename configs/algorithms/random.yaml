# Random antipodal sampler: the baseline of `grasptool evaluate`. Lengths in metres.
# Samples point pairs of the cloud whose normals are roughly opposite and roughly along the
# line joining them, within the gripper's opening, then a random approach about that line.
seed: 0                      # same cloud + config + seed = same grasps
n_pairs: 20000               # random point pairs drawn
max_angle_deg: 20.0          # largest angle between a normal and the line joining the pair (antipodal cone)
normal_k: 16                 # neighbours for normals when the cloud has none
approach_samples: 4          # random approaches tried about each pair's closing line
clearance: 0.005             # opening kept beyond the pair's distance (m)
from_viewpoint: true         # only approaches coming from the sensor's side (the side that was seen)
check_collision: true        # drop grasps whose fingers or palm (fully open) contain cloud points
n_grasps: 20                 # grasps returned, best antipodal score first
