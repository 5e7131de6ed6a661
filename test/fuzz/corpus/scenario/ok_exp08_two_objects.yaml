# Experiment 8 (dynamic): two objects in the open area. The ego drives east
# along y = 3.8 (box B2 is on the line); one object drives west towards it,
# another comes south out of the cross aisle and crosses its path.
name: exp08_two_objects
description: dynamic, one oncoming and one crossing object in the open area
ego_start: 1.5 3.8 0.0
ego_goal: 21.0 3.8 0.0
ego_route: 7.6 3.8, 8.1 3.15, 9.3 3.15, 9.8 3.8   # reference line below B2
map: ../maps/warehouse.yaml
seed: 8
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
gps_rate: 1
gps_sigma_position: 0.01
gps_sigma_yaw: 0.02

object:
  id: 1
  behaviour: path
  radius: 0.3
  height: 0.6
  speed: 0.6
  waypoints: 21.5 3.6, 10.0 3.6
object:
  id: 2
  behaviour: path
  radius: 0.3
  height: 0.6
  speed: 0.6
  start_delay: 3.0
  waypoints: 12.0 9.0, 12.0 1.0
