# Experiment 2 (static): along aisle A1 (centre line y = 7.1) past box B4,
# which sticks out of shelf R1 and narrows the aisle to 1.6 m.
name: exp02_static_aisle
description: static, aisle A1 narrowed by box B4
ego_start: 2.8 7.1 0.0
ego_goal: 21.0 7.1 0.0
map: ../maps/warehouse.yaml
seed: 2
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
gps_rate: 10
gps_sigma_position: 0.01
gps_sigma_yaw: 0.02
