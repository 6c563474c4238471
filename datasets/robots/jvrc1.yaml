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
# 100 N m allow (about 0.04 m). The trunk bends 0.2 rad at most (gridwalk walk --steps
# datasets/walks/jvrc1_duck_walk.yaml: CoP margin 10.7 mm; the same walk bent 0.3 and 0.5 rad,
# 10.7 and 8.0 mm).
lowest: {waist_drop: 0.24, chest_pitch: 0.2}
servo: {kp_leg: 10000, kd_leg: 100, kp_body: 600, kd_body: 12}
# Sideways steps land at most 0.05 m beyond the standard spacing: so (gridwalk walk --steps
# datasets/walks/jvrc1_side_walk.yaml) JVRC-1 keeps its CoP 10 mm inside its 0.08 m wide soles;
# 0.10 m out, 4 mm walking forward and at the soles' edges stepping in place; 0.15 m out, at
# their edges.
steps: {max_step_out: 0.05}
# The ankle stabilizer: the physics' default gains.
stabilizer: {gain: 0.5, damping: 0.05}
# Its feet are meshes: the contact bricks, 0.2 x 0.08 m, their bottom at the sole frames. Their
# material is ten times as stiff as the physics' default: standing on one sole the corners'
# springs hold 4 (k/2) (0.04 m)^2 = 3200 N m/rad against the 510 N m/rad (m g z, 62.4 kg at
# 0.834 m) that tips it over the sole's edge. At the default 1e5 N/m (320 N m/rad) it rocked on
# its soles' edges and fell stepping sideways (the side walk above falls in its fifth step at
# 2e5 N/m); at 2e6 N/m it bounces on them standing.
soles: {half_size: [0.10, 0.04, 0.01], stiffness: 1.0e6}
