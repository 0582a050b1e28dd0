# MP-Net inferred from demonstrations by share_rl_envs.primitives.inference (docs/mpnet_inference.md).
# Source: 20 SpaceMousePerson demos of ShareRL/HanDD-6DoF-v2, seeds 0..; 20 successful demos used, pose from ['sim'].
# Units are SI (m, rad, m/s, rad/s, N, s); the comments give mm and deg. Edit any number: MPNet.from_yaml validates the result.
# Contact: F/T z reading above 1.29 N (reset reading -0.03 N + 5 x 0.26 N robust std, at least 1 N), or a commanded descent that does not happen.
# Phases (aligned signatures, demos having each): free/still (20) -> free/down (19) -> contact/still (20) -> free/down + contact/down (20)
# Signature sequences of the demos: 5 distinct; the consensus is shared by 11 of 20, the others are aligned to it.
# Not inferred (edit freely): the reset's tolerances and time limit, the terminal hold and retract.
# Note: merged phases free/down + contact/down: the same control law on both sides of the event

name: "handd_inferred"
start: P1_align
reset: P0_reset
terminal: [hold, retract]

# what follows each primitive, by the outcome of its stop
transitions:
  P0_reset: {reached: P1_align, timeout: P1_align}
  P1_align: {reached: P2_approach, timeout: retract}
  P2_approach: {contact: P3_search, timeout: retract}
  P3_search: {z_below: P4_push, timeout: retract}
  P4_push: {latched: hold, timeout: retract}

primitives:

# P0_reset: the demos' start poses, x +19.2 +- 4.2 mm, y +0.2 +- 5.9 mm, z +5.6 +- 1.2 mm, a -0.1 +- 11.3 deg, b -1.6 +- 9.3 deg, c +3.5 +- 12.3 deg
- name: P0_reset
  description: "reset: the demos' start poses, mean and std per axis (tolerances and time limit not inferred)"
  #          [x, y, z, a, b, c]
  modes: [position, position, position, position, position, position]
  setpoint: [0.0192, 0.0002, 0.0056, -0.001, -0.028, 0.061]
  setpoint_std: [0.0042, 0.0059, 0.0012, 0.197, 0.163, 0.214]
  stop:
  - {type: pose_reached, outcome: reached, tolerance: 0.001, angle_tolerance: 0.0175}
  - {type: time_limit, outcome: timeout, seconds: 4.0}

# P1_align: free/still, in 20 of 20 demos, 0.8..2.4 s
#   x: held (moved less than 0.5 mm, or only as the contact pushed it, in 20 of 20 demos)
#   y: held (moved less than 0.5 mm, or only as the contact pushed it, in 20 of 20 demos)
#   z: held (moved less than 0.5 mm, or only as the contact pushed it, in 18 of 20 demos)
#   a: position target 0.1 deg = where the demos ended (std 0.5 deg; they started with std 11.3 deg)
#   b: position target -0.1 deg = where the demos ended (std 0.5 deg; they started with std 9.3 deg)
#   c: held (moved less than 0.5 deg, or only as the contact pushed it, in 20 of 20 demos)
#   stop reached: every position target within 0.5 mm / 1.1 deg (the largest error at the end of a demo)
#   stop time limit 3.6 s = 1.5 x the longest demo here (durations 0.8..2.4 s, median 1.4 s)
- name: P1_align
  description: "free/still in 20 demos, 0.8..2.4 s: a target 0.1 deg, b target -0.1 deg"
  #          [x, y, z, a, b, c]
  modes: [position, position, position, position, position, position]
  setpoint: [null, null, null, 0.001, -0.002, null]
  setpoint_std: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  stop:
  - {type: pose_reached, outcome: reached, tolerance: 0.0005, angle_tolerance: 0.02}
  - {type: time_limit, outcome: timeout, seconds: 3.6}

# P2_approach: free/down, in 19 of 20 demos, 0.4..1.3 s
#   x: held (moved less than 0.5 mm, or only as the contact pushed it, in 19 of 19 demos)
#   y: held (moved less than 0.5 mm, or only as the contact pushed it, in 19 of 19 demos)
#   z: velocity -9.9 mm/s = the demos' median command (per demo -11.2..-9.1 mm/s, held steady in 100% of the steps)
#   a: held (moved less than 0.5 deg, or only as the contact pushed it, in 19 of 19 demos)
#   b: held (moved less than 0.5 deg, or only as the contact pushed it, in 19 of 19 demos)
#   c: held (moved less than 0.5 deg, or only as the contact pushed it, in 19 of 19 demos)
#   stop contact: F/T reading z above 2.5 N, halfway between 0.6 N (the highest value in every demo's phase but its last 7 steps) and 4.3 N (reached within 3 steps of the phase's end by 80% of the demos, by all in the next phase); runners-up: pose z below (gap 4.9)
#   stop time limit 2.0 s = 1.5 x the longest demo here (durations 0.4..1.3 s, median 0.5 s)
- name: P2_approach
  description: "free/down in 19 demos, 0.4..1.3 s: z velocity -9.9 mm/s"
  #          [x, y, z, a, b, c]
  modes: [position, position, velocity, position, position, position]
  setpoint: [null, null, -0.0099, null, null, null]
  setpoint_std: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  stop:
  - {type: force_threshold, outcome: contact, axis: z, threshold: 2.5, direction: above}
  - {type: time_limit, outcome: timeout, seconds: 2.0}

# P3_search: contact/still, in 20 of 20 demos, 1.9..3.9 s
#   x: learned - the demos disagree: moved in 20 of 20, by -29.3..-9.6 mm (each from where it started, std 4.2 mm), at no common steady speed; a target would be privileged: the slot's in-plane pose is known only up to calibration. Bounds +-20.0 mm/s = the largest command of the demos
#   y: learned - the demos disagree: moved in 14 of 20, by -7.8..+15.2 mm (each from where it started, std 5.9 mm), at no common steady speed; a target would be privileged: the slot's in-plane pose is known only up to calibration. Bounds +-20.0 mm/s = the largest command of the demos
#   z: force -4.6 N = minus the median F/T reading (+3.7..+5.2 N over the demos) while the demos pushed (-2.0 mm/s) and z did not follow in 87% of the steps (a press)
#   a: held (moved less than 0.5 deg, or only as the contact pushed it, in 20 of 20 demos)
#   b: held (moved less than 0.5 deg, or only as the contact pushed it, in 20 of 20 demos)
#   c: learned - the demos disagree: moved in 17 of 20, by -21.1..+23.0 deg (each from where it started, std 12.3 deg), at no common steady speed; a target would be privileged: the slot's in-plane pose is known only up to calibration. Bounds +-43.0 deg/s = the largest command of the demos
#   stop z_below: pose z below -1.2 mm, halfway between -0.7 mm (the lowest value in every demo's phase but its last 7 steps) and -1.6 mm (reached within 3 steps of the phase's end by 80% of the demos, by all in the next phase); or the learned termination lambda(o) (fires only when a success classifier is attached)
#   stop time limit 5.9 s = 1.5 x the longest demo here (durations 1.9..3.9 s, median 3.1 s)
- name: P3_search
  description: "contact/still in 20 demos, 1.9..3.9 s: x learned, y learned, z force -4.6 N, c learned"
  #          [x, y, z, a, b, c]
  modes: [velocity, velocity, force, position, position, velocity]
  setpoint: [0.0, 0.0, -4.6, null, null, 0.0]
  setpoint_std: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  # the policy drives these axes: action -1..1 maps onto low..high (m/s, rad/s)
  action: {axes: [x, y, c], low: [-0.02, -0.02, -0.75], high: [0.02, 0.02, 0.75]}
  stop:
  - {type: any_of, conditions: [{type: pose_threshold, outcome: z_below, axis: z, value: -0.0012, direction: below}, {type: learned, outcome: z_below, name: success, threshold: 0.5}]}
  - {type: time_limit, outcome: timeout, seconds: 5.9}

# P4_push: free/down + contact/down, in 20 of 20 demos, 1.9..3.1 s
#   x: held (moved less than 0.5 mm, or only as the contact pushed it, in 18 of 20 demos)
#   y: held (moved less than 0.5 mm, or only as the contact pushed it, in 19 of 20 demos)
#   z: velocity -9.8 mm/s = the demos' median command (per demo -10.3..-8.3 mm/s, held steady in 84% of the steps)
#   a: held (moved less than 0.5 deg, or only as the contact pushed it, in 20 of 20 demos)
#   b: held (moved less than 0.5 deg, or only as the contact pushed it, in 20 of 20 demos)
#   c: held (moved less than 0.5 deg, or only as the contact pushed it, in 16 of 20 demos)
#   stop latched: 20 of 20 demos latched the plug in this phase
#   stop time limit 4.7 s = 1.5 x the longest demo here (durations 1.9..3.1 s, median 2.2 s)
- name: P4_push
  description: "free/down + contact/down in 20 demos, 1.9..3.1 s: z velocity -9.8 mm/s"
  #          [x, y, z, a, b, c]
  modes: [position, position, velocity, position, position, position]
  setpoint: [null, null, -0.0098, null, null, null]
  setpoint_std: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  stop:
  - {type: success, outcome: latched}
  - {type: time_limit, outcome: timeout, seconds: 4.7}

# hold: not in the demos (their episodes end when the plug latches); holds the pose for a moment
- name: hold
  description: "hold the latched plug (terminal; not in the demos: a 6-DoF episode ends at the latch)"
  #          [x, y, z, a, b, c]
  modes: [position, position, position, position, position, position]
  setpoint: [null, null, null, null, null, null]
  setpoint_std: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  stop:
  - {type: time_limit, outcome: done, seconds: 0.2}

# retract: not in the demos; the failure path back to the start height
- name: retract
  description: "retract to the demos' start height after a failure (terminal; not in the demos)"
  #          [x, y, z, a, b, c]
  modes: [position, position, position, position, position, position]
  setpoint: [null, null, 0.005, null, null, null]
  setpoint_std: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  stop:
  - {type: pose_reached, outcome: done, tolerance: 0.0005, angle_tolerance: 0.0087}
  - {type: time_limit, outcome: timeout, seconds: 3.0}
