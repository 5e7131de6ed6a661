# Experiment 5 (dynamic): overtaking. A slow object drives ahead of the ego in
# the same direction along aisle A2 (y = 10.45, clear of boxes B5 and B6).
name: exp05_overtaking
description: dynamic, overtaking a slow object in aisle A2
ego_start: 2.8 10.3 0.0
ego_goal: 21.0 10.3 0.0
ego_route: 4.0 10.45, 20.0 10.45   # reference line clear of B6 and B5
map: ../maps/warehouse.yaml
seed: 5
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
gps_rate: 10
gps_sigma_position: 0.01
gps_sigma_yaw: 0.02

object:
  id: 1
  behaviour: path
  radius: 0.3
  height: 0.6
  speed: 0.3
  waypoints: 5.0 10.45, 21.5 10.45
