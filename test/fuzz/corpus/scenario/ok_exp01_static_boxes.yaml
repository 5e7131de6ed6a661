# Experiment 1 (static): a cluttered route. From the west end of the open
# area past boxes B1 and B2, into the cross aisle and past box B6 at the
# A2 junction, up to aisle A3. The straight line from start to goal is
# blocked; the global path passes close to the boxes (paper Sec. VII-B).
name: exp01_static_boxes
description: static, global path close to boxes B1, B2, B6
ego_start: 1.5 2.6 0.0
ego_goal: 12.0 13.6 1.5708
ego_route: 4.0 3.6, 7.0 3.2, 10.0 3.2, 12.0 4.6   # reference line around B1, B2
map: ../maps/warehouse.yaml
seed: 1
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
gps_rate: 0.5
gps_sigma_position: 0.1
gps_sigma_yaw: 0.02
