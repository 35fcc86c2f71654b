# Does the learned C-shape order (rank learned) hold up when the simulation it was trained in
# changes? (python -m grasptool.reports.eval_sensitivity, make reproduce-eval-sensitivity-learned)
# The model was trained on poses 0-19 under configs/sim as they are, so this study runs on the
# test poses 20-29, on the objects that fit the gripper, beside the gravity order it re-ranks.
# Top 1 only: the table reports top-1 and the study stays near 20 min on 2 cores.

algorithms: [cshape-learned, cshape-gravity]   # evaluate adds the random antipodal baseline
corpus: clouds
gripper: lacquey_fetch
poses: 10
first_pose: 20
top: 1
seed: 0
objects: [electric_drill, golden_box, golden_cylinder, golden_sphere, kinect, milk_carton, mug, shampoo_bottle,
          spray_bottle, teddy_bear, telephone_handset, u_part, vase, water_bottle, wine_glass]
set: []
reference: default

variants:
  - name: default
    why: "configs/sim/object.yaml and protocol.yaml as they are: the simulation the model was trained in"
    set: []
  - name: heavier
    why: "a 0.5 kg object (a full bottle): twice the weight the fingers must hold by friction"
    set: [physics.mass=0.5]
  - name: low-friction
    why: "object friction 0.5 instead of 0.8 (smooth plastic, glazed ceramic); bullet multiplies it with the pads' 1.0"
    set: [physics.lateral_friction=0.5]
  - name: hard-pads
    why: "finger pads of hard plastic (friction 0.5) instead of rubber (1.0)"
    set: [protocol.finger_friction=0.5]
  - name: positioning-error
    why: "robot positioning error, about 5 mm and 2 degrees (standard deviation per axis) on every executed grasp"
    set: [protocol.position_noise=0.005, protocol.rotation_noise=0.035]
