# Experiment 3 with a reactive object (paper Sec. VII-C, C-DynoJEPP): a
# head-on encounter in an aisle with an object that senses the ego within
# 4 m (line of sight, 360 degrees) and avoids it (sim/reactive_avoidance.h,
# keeping right).
#
# Why not exp03_head_on's geometry (issue #6): there (aisle A3, 2.4 m, next
# to the cross aisle's free end) the object yields even to a robot that
# drives blind down the centre line, and DynoJEPP loses no time either: it
# swerves aside at its cruise speed (152 steps, path 12.20 m for 12.0 m), so
# cooperation had nothing to gain (C-DynoJEPP 151-153 steps for all ten
# weights; it did swerve less, path 12.02 m at w = 0.5). Here the encounter
# is in the right half of aisle A1 (2.2 m wide, y in [6.0, 8.2], away from
# the cross-aisle junction and box B4) with a larger robot (radius 0.45 m,
# a cart): passing needs both to move aside. With the object on the centre
# line the ego cannot keep d_ros = 0.3 + 0.45 + 0.15 m from it and d_os =
# 0.375 m from the wall (it needs 1.275 m from the wall, the aisle's half
# width is 1.1 m), so DynoJEPP, predicting the object straight on, must slow
# or wait until it sees the object move; the object, sensing the ego, does
# move to its side (it can reach y = 7.75, leaving 1.375 m to an ego at the
# south wall), which is what C-DynoJEPP's cooperation factors assume. A
# robot driving the centre line blind is hit (the object alone cannot clear
# it); one keeping to the south side passes (test/sim/route_controller_test.cc).
name: exp03_reactive
description: dynamic, head-on in aisle A1 with a large reactive object
ego_start: 8.0 7.1 0.0
ego_goal: 21.0 7.1 0.0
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

# A cart driving west along A1, head-on towards the ego; it starts after
# 6 s so that they meet near x = 16.
object:
  id: 1
  behaviour: reactive
  radius: 0.45
  height: 0.6
  speed: 0.8
  max_accel: 1.0
  max_yaw_rate: 1.5
  start_delay: 6.0
  sensing_range: 4.0
  waypoints: 21.3 7.1, 3.0 7.1
