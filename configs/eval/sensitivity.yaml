# Sensitivity of the grasp-success rates to the simulation's assumptions
# (python -m grasptool.reports.eval_sensitivity, make reproduce-eval-sensitivity).
# `grasptool evaluate` runs once per variant with the variant's --set overrides; everything else
# is the evaluation of results/eval. Every variant plans on the same clouds (the resting-pose drop
# before the scan keeps configs/sim/object.yaml), so the same grasps are executed and only the
# trials' physics differ.

algorithms: [cshape-best, cshape, pca]   # evaluate adds the random antipodal baseline
corpus: clouds
gripper: lacquey_fetch
poses: 5                                 # per object
top: 3                                   # grasps executed per pose; the table reports top-1
seed: 0
objects: null                            # null: every corpus object (or a list of names)
set: []                                  # --set items given to every variant, before its own
reference: default                       # the variant the others are compared with

variants:
  - name: default
    why: "configs/sim/object.yaml and protocol.yaml as they are (0.25 kg, friction 0.8, rubber pads 1.0)"
    set: []
  - name: heavier
    why: "a 0.5 kg object (a full bottle): twice the weight the fingers must hold by friction"
    set: [physics.mass=0.5]
  - name: lighter
    why: "a 0.1 kg object (an empty carton); its drops at 30 solver iterations are the solver not converging (docs/execute.md)"
    set: [physics.mass=0.1]
  - name: low-friction
    why: "object friction 0.5 instead of 0.8 (smooth plastic, glazed ceramic); bullet multiplies it with the pads' 1.0"
    set: [physics.lateral_friction=0.5]
  - name: no-torsional-friction
    why: "no spinning friction: the rigid point-contact limit, nothing resists the object pivoting about the closing line"
    set: [physics.spinning_friction=0]
  - name: hard-pads
    why: "finger pads of hard plastic (friction 0.5) instead of rubber (1.0)"
    set: [protocol.finger_friction=0.5]
  - name: positioning-error
    why: "robot positioning error, about 5 mm and 2 degrees (standard deviation per axis) on every executed grasp"
    # a spread: evaluate seeds every pose apart (protocol.seed, object, pose)
    set: [protocol.position_noise=0.005, protocol.rotation_noise=0.035]
  - name: finer-steps
    why: "half the time step (1/240 s) and twice the solver iterations (60): a drop that remains is not the integrator's or the iterative solver's creep"
    set: [protocol.time_step=0.004166666666666667, protocol.solver_iterations=60]
  - name: more-iterations
    why: "the same 1/120 s step with 100 solver iterations instead of 30: how far the iterative contact solver is from converged"
    set: [protocol.solver_iterations=100]
# Left out for want of a key: softer contacts (contact stiffness and damping are bullet's defaults
# and not configurable here).
