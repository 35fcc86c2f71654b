# Grasp-execution protocol for `grasptool execute` / `grasptool evaluate` (pybullet, floating gripper).
# Phases: settle -> approach from the pre-grasp -> close -> lift -> hold -> shake.
# The thesis (sec. 7.2 D) recommends: reach, grasp, lift and hold for 30 s.

# --- simulation ---
time_step: 0.008333333333333333   # s per physics step (1/120 s). Measured on 7 grasps (box, cylinder, cup, sphere;
                                  # 4 grippers): the same verdicts as 1/240 s at 0.86 s instead of 1.47 s CPU per
                                  # trial with the 30 s hold (fingers move < 1 mm per step)
solver_iterations: 30             # constraint-solver iterations per step (pybullet's default 50 costs 1.5x, same verdicts;
                                  # the grip force does not depend on it: it is an explicit joint torque)
check_every: 0.05                 # s between grasp checks during lift, hold and shake
# opt-in speed options, off by default: each changes some verdicts (docs/execute.md, "Speed")
hold_check_every: null            # s between checks during the hold only (null: check_every)
engine_parameters: {}             # more pybullet setPhysicsEngineParameter keys, e.g. {solverResidualThreshold: 1.0e-4}

# --- motion ---
settle_time: 0.3                  # s the object rests on the table before the approach starts
pregrasp_offset: 0.10             # m back along -approach where the gripper starts (fingers open)
approach_speed: 0.15              # m/s from the pre-grasp to the grasp pose
close_speed: 0.10                 # m/s finger closing speed (fingertip speed for revolute fingers)
close_time: 1.0                   # s at most to close; closing ends earlier when the fingers stall
lift_height: 0.15                 # m lifted straight up (world +z) after closing
lift_speed: 0.10                  # m/s
hold_time: 30.0                   # s held still in the air (simulated)
base_max_force: 500.0             # N the drive that moves the floating gripper may apply

# --- shakes after the hold: a sine along each axis in turn (world frame) ---
shake_axes: [x, y, z]             # axes shaken in this order; [] disables the shakes
shake_amplitude: 0.03             # m peak displacement
shake_frequency: 2.0              # Hz (peak acceleration = amplitude * (2 pi f)^2, 4.7 m/s^2 here)
shake_cycles: 2                   # sine periods per axis

# --- gripper physics ---
finger_friction: 1.0              # lateral friction of the finger pads (rubber); bullet multiplies it with the object's

# --- verdicts ---
approach_push_tolerance: 0.015    # m the object may be pushed during the approach before it counts as a collision
approach_track_tolerance: 0.01    # m the gripper may lag its target (blocked) before it counts as a collision
table_contact_force: 1.0          # N normal force between gripper and table on approach that counts as a collision
approach_contact_force: 5.0       # N normal force between gripper and object on approach that counts as a collision
                                  # (a brushing finger pushes a 0.25 kg object with ~1.5 N; landing on it, far more)
drop_slip: 0.20                   # m of object motion relative to the gripper (since closing) that counts as dropped.
                                  # Large on purpose: an object swinging about a fingertip pinch moves its centre
                                  # 5-10 cm yet stays in the hand (held, as the 30 s criterion asks); losing the
                                  # contact or touching the table again is what drops it. Slip is reported per trial.
lost_contact_time: 0.1            # s without any gripper-object contact that counts as dropped

# --- arm mode (--mode arm): the robot carries the gripper ---
arm_base_offset: [-0.45, 0.0, 0.0]  # robot base from the object: dx, dy (m) on the table top, yaw (deg)
arm_planner: RRTConnect           # OMPL planner for the motion to the pre-grasp (any of plan-motion's 23)
arm_plan_time: 5.0                # s planning time limit
arm_max_force: 200.0              # N m per joint for the position-controlled arm joints

# --- execution noise (models robot positioning error; 0 = exact) ---
position_noise: 0.0               # m, std of a Gaussian offset added to each grasp position
rotation_noise: 0.0               # rad, std of a random rotation added to each grasp
seed: 0                           # seed of the noise (trial i uses [seed, i])
