# JVRC-1 (../shared/datasets/jvrc1/urdf/jvrc1.urdf, BSD-2; give its path with --robot): hips
# pitch-roll-yaw and ankles roll-pitch (the legs' IK is numerical), the waist yaw-pitch-roll,
# the cameras lcamera / rcamera.
robot: jvrc1
legs:
  # The sole: 0.108 m below the ankle, 0.03 m ahead (its contact surface is about
  # +-0.10 x +-0.04 m there).
  left: {joints: [L_HIP_P, L_HIP_R, L_HIP_Y, L_KNEE, L_ANKLE_R, L_ANKLE_P], sole: L_ANKLE_P_S, sole_offset: [0.03, 0.0, -0.108]}
  right: {joints: [R_HIP_P, R_HIP_R, R_HIP_Y, R_KNEE, R_ANKLE_R, R_ANKLE_P], sole: R_ANKLE_P_S, sole_offset: [0.03, 0.0, -0.108]}
# The head's stereo pair: the URDF's sensors say 640 x 480 px, 1.0 rad across; the links are
# optical frames (x right, y down, z forward) looking 30 deg down, 0.06 m apart.
cameras: {left: lcamera, right: rcamera, width: 640, height: 480, hfov_deg: 57.29578}
trunk: {pitch: WAIST_P, yaw: WAIST_Y}
neck: {pitch: NECK_P, yaw: NECK_Y}
standard_upper: {L_SHOULDER_R: 0.2, R_SHOULDER_R: -0.2, L_ELBOW_P: -0.3, R_ELBOW_P: -0.3}
folded_arms: {L_SHOULDER_R: 0.0, R_SHOULDER_R: 0.0, L_SHOULDER_P: 0.0, R_SHOULDER_P: 0.0}
# The lowest posture asked for; the planner takes the mass point down only as far as the knees'
# 100 N m allow (about 0.04 m). The trunk bends 0.2 rad at most: in physics (gridwalk walk
# --steps datasets/walks/jvrc1_duck_walk.yaml) JVRC-1 bending its waist 0.3 or 0.5 rad over a
# step walks with the CoP at its soles' edges (its upper body is half its mass).
lowest: {waist_drop: 0.24, chest_pitch: 0.2}
servo: {kp_leg: 10000, kd_leg: 100, kp_body: 600, kd_body: 12}
# Sideways steps land at most 0.05 m beyond the standard spacing: stepping 0.10 m out
# (gridwalk walk with six such steps, 0.7 s single and 0.1 s double support) JVRC-1 rolls out over
# a sole's outer edge in the fourth step; 0.05 m out (eight steps) it walks them (tilt 7.5 deg).
# Its soles are 0.08 m wide.
steps: {max_step_out: 0.05}
# The ankle stabilizer damps the trunk's tilt three times as much as the project's robot's: at
# 0.05 rad s/rad JVRC-1's roll grows step by step (to 4.8 deg in its duck walk, then it rolls out
# over the outer edge of a sole); at 0.15 its flat walk keeps the CoP 25 mm inside the sole
# brick (gridwalk walk --steps datasets/walks/jvrc1_flat_walk.yaml, README "Other robots").
stabilizer: {gain: 0.5, damping: 0.15}
# Its feet are meshes: the contact bricks, 0.2 x 0.08 m, their bottom at the sole frames.
soles: {half_size: [0.10, 0.04, 0.01]}
