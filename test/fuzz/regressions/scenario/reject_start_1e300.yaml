# Experiment 3 (dynamic): head-on in aisle A3 (2.4 m wide, y = 13.6). The
# object drives the aisle's centre line towards the ego and does not give way.
name: exp03_head_on
description: dynamic, head-on encounter in aisle A3
ego_start: 1e300 -1e300 0.0
ego_goal: 15.0 13.6 0.0
map: ../maps/warehouse.yaml
seed: 3
dt: 0.1
max_steps: 300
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

# A robot driving west along A3, head-on towards the ego.
object:
  id: 1
  behaviour: path
  radius: 0.3
  height: 0.6
  speed: 0.8
  max_accel: 1.0
  max_yaw_rate: 1.5
  start_delay: 0.0
  sensing_range: 4.0
  waypoints: 19.0 13.6, 3.0 13.6
