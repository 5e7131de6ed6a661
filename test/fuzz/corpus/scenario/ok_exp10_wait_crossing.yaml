# Experiment 10 (dynamic): a crossing where waiting is right. The ego drives
# west along aisle A1; a large slow object (radius 0.45 m) comes south down
# the cross aisle and reaches A1 about when the ego does, then leaves into
# the open area. Racing it through the junction is unsafe; waiting for it to
# pass is the safe choice (paper Sec. VII-B).
name: exp10_wait_crossing
description: dynamic, a large slow object crosses aisle A1 at the junction
ego_start: 21.0 7.1 3.14159
ego_goal: 3.0 7.1 3.14159
map: ../maps/warehouse.yaml
seed: 10
dt: 0.1
max_steps: 500
goal_tolerance: 0.3
ego_radius: 0.3
ego_max_speed: 1.0
ego_max_yaw_rate: 1.5
camera_position: 0.1 0.0 0.5     # body frame (x forward, z up), m
camera_tilt: 0.0                 # rad, positive pitches the camera down
camera_hfov_deg: 87
camera_vfov_deg: 58
camera_min_depth: 0.3
camera_max_depth: 10.0
depth_sigma: 0.1                 # m, per-pixel depth noise (paper Sec. VII-A)
landmark_spacing: 0.5
landmark_heights: 0.3 0.8 1.3 1.8
odometry_sigma_translation: 0.01
odometry_sigma_rotation: 0.005
gps_rate: 0
gps_sigma_position: 0.1
gps_sigma_yaw: 0.02

object:
  id: 1
  behaviour: path
  radius: 0.45
  height: 0.8
  speed: 0.5
  start_delay: 2.0
  waypoints: 12.0 12.0, 12.0 2.0
