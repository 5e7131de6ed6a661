# Experiment 9 (dynamic): three objects. The ego drives north up the cross
# aisle from the open area to aisle A3 and crosses the three aisles' traffic:
# one object in each of A1 (west-bound), A2 (east-bound) and A3 (west-bound).
name: exp09_three_objects
description: dynamic, crossing traffic in aisles A1, A2 and A3
ego_start: 12.0 2.0 1.5708
ego_goal: 12.0 13.0 1.5708
map: ../maps/warehouse.yaml
seed: 9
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
gps_rate: 0
gps_sigma_position: 0.1
gps_sigma_yaw: 0.02

object:
  id: 1
  behaviour: path
  radius: 0.3
  speed: 0.7
  waypoints: 16.0 7.3, 3.0 7.3
object:
  id: 2
  behaviour: path
  radius: 0.3
  speed: 0.7
  waypoints: 4.0 10.45, 20.0 10.45
object:
  id: 3
  behaviour: path
  radius: 0.3
  speed: 0.7
  start_delay: 1.0
  waypoints: 20.0 14.1, 3.0 14.1
