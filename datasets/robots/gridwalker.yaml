# The project's own robot (datasets/robot/gridwalker.urdf): the defaults the tools use without
# --robot-config, written out as a model for other robots' files (see
# libloco/include/gridwalk/loco/robot_config.hpp for every key).
robot: gridwalker
legs:
  # Six joints each, from the root to the foot: three at the hip, the knee, two at the ankle.
  left: {joints: [LLEG_HIP_Y, LLEG_HIP_R, LLEG_HIP_P, LLEG_KNEE, LLEG_ANKLE_P, LLEG_ANKLE_R], sole: LLEG_SOLE}
  right: {joints: [RLEG_HIP_Y, RLEG_HIP_R, RLEG_HIP_P, RLEG_KNEE, RLEG_ANKLE_P, RLEG_ANKLE_R], sole: RLEG_SOLE}
cameras: {left: CAMERA_L_OPTICAL, right: CAMERA_R_OPTICAL}
trunk: {pitch: CHEST_P, yaw: CHEST_Y}
neck: {pitch: HEAD_P, yaw: HEAD_Y}
# The standard walking posture's upper body [rad]: arms a little out and bent.
standard_upper: {LARM_SHOULDER_R: 0.2, RARM_SHOULDER_R: -0.2, LARM_ELBOW: -0.3, RARM_ELBOW: -0.3, LARM_SHOULDER_P: 0.05, RARM_SHOULDER_P: 0.05}
# The narrowest posture's arms [rad] (the trunk twisted as well).
folded_arms: {LARM_SHOULDER_R: 0.0, RARM_SHOULDER_R: 0.0, LARM_SHOULDER_P: 0.0, RARM_SHOULDER_P: 0.0}
# The lowest posture: the mass point this much lower [m], the trunk bent forward [rad].
lowest: {waist_drop: 0.24, chest_pitch: 0.85}
# Sideways steps: a swing sole lands at most this much beyond the standard spacing [m].
steps: {max_step_out: 0.15}
# Joint servo gains: legs, and trunk, neck and arms [N m/rad, N m s/rad].
servo: {kp_leg: 10000, kd_leg: 100, kp_body: 600, kd_body: 12}
# The physics' ankle stabilizer: the trunk's tilt [rad/rad] and its rate [rad s/rad] fed back to
# the stance ankles.
stabilizer: {gain: 0.5, damping: 0.05}
