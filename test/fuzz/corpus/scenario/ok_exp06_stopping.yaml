# Experiment 6 (dynamic): an object that stops. It comes towards the ego
# along aisle A3, stops in the aisle for 15 s (at x = 11, off the centre
# line), then drives on. The ego has to pass a standing obstacle after having
# seen it move.
name: exp06_stopping
description: dynamic, an oncoming object stops in aisle A3
ego_start: 3.0 13.6 0.0
ego_goal: 19.0 13.6 0.0
map: ../maps/warehouse.yaml
seed: 6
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
gps_rate: 0.5
gps_sigma_position: 0.1
gps_sigma_yaw: 0.02

object:
  id: 1
  behaviour: path
  radius: 0.3
  height: 0.6
  speed: 0.6
  waypoints: 17.0 13.4, 11.0 13.4 15.0, 4.0 13.4
