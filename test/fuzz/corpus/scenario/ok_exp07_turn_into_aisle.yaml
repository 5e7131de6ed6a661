# Experiment 7 (dynamic): an object turns into the ego's aisle. The ego
# drives east along aisle A1 (past box B4); the object comes south down the
# cross aisle and turns west into A1, towards the ego.
name: exp07_turn_into_aisle
description: dynamic, an object turns from the cross aisle into aisle A1
ego_start: 2.8 7.1 0.0
ego_goal: 21.0 7.1 0.0
map: ../maps/warehouse.yaml
seed: 7
dt: 0.1
max_steps: 400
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
gps_rate: 0.2
gps_sigma_position: 0.01
gps_sigma_yaw: 0.02

object:
  id: 1
  behaviour: path
  radius: 0.3
  height: 0.6
  speed: 0.7
  start_delay: 1.0
  waypoints: 12.0 13.0, 12.0 7.3, 4.0 7.3
