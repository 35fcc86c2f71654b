# auto: several algorithms on one object, their grasps on one scale (grasptool/grasping/auto.py,
# docs/execute.md). The defaults of the model; tests/test_config_defaults.py keeps them equal.

# calibrated: every member runs and all their grasps are ranked by the modelled chance that they
# hold (each member's own score through a logistic fit on the public train objects, the model in
# configs/models/auto_calibration.json, `make train-auto-calibration`); objects outside the fit's
# range of height and footprint fall back to `order`. order: the object's class (below) gives the
# members' order and the first member with grasps answers.
rank: calibrated
members: [cshape-learned, boundary-top, pca, random]
calibration: null        # the model JSON; null: configs/models/auto_calibration.json

# The classes and their orders were chosen on the train part of the public objects
# (results/eval-public/): each object is classed flat, upright or wide.

# flat: the top lies lower above the table than a side grasp's finger band needs (m under the band)
flat_clearance: 0.003
# the narrowest footprint must leave this much of the opening on each side for a side grasp (m)
width_margin: 0.004
upright: [cshape-learned, boundary-top, pca, random]
flat: [boundary-top, cshape-learned, pca, random]
wide: [cshape-learned, boundary-top, pca, random]
# a footprint under this many finger widths is small: boundary gets shorter finger candidates
small_factor: 2.0
small_min_finger: 0.01   # m, the shortest finger candidate on a small outline
small_step: 0.005        # m between step points on a small outline
top_k: 5                 # grasps returned
fill: false              # fill up to top_k with the next members' grasps
table_plane: null        # [a, b, c, d] when known; the scene context's table wins
