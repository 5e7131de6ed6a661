# Experiment 4 (dynamic): perpendicular crossing. The ego drives east along
# aisle A2 (y = 10.3; box B6 at the junction narrows it); an object comes
# west along aisle A3, turns south into the cross aisle at x = 12.8 and
# crosses A2 in front of the ego, on to the open area. A robot driving the
# reference line blind at 0.7 m/s is hit by it at the junction
# (test/sim/route_controller_test.cc).
#
# Why this geometry (issue #6; the first version had the object drive north
# at x = 12.3, 0.7 m/s): with ego and object at the same speed on a
# collision course the object keeps a constant bearing of 45 degrees, just
# outside the camera's 87 degree field of view (+-43.5), and coming from the
# south it is hidden behind shelf R2 and box B6 until it is at the ego's
# lane; it was first seen 0.9 m away, for 2 frames of 2-3 nearly collinear
# points, and the ego had no chance. Now:
#  - the object comes from the north, where no box stands at the junction
#    (B6 is on the south-west side), on the east half of the cross aisle
#    (x = 12.8: a longer line of sight past the corner of shelf R3);
#  - it drives at 0.4 m/s, so its collision-course bearing is about 26-30
#    degrees (atan(0.4 / 0.7-0.8)), well inside the field of view;
#  - it starts at x = 15.3 in A3 (no start delay) so that it still reaches
#    the junction when a blind ego does.
# Measured with the blind route follower (test/sim/crossing_visibility_test.cc):
# first seen at frame 85, 4.8 m away at a bearing of 27 degrees; well
# observed (>= 6 non-collinear points, prediction/track_gate.h) from frame
# 87 and trusted from frame 89, 4.5 m and about 5 s before the hit at frame
# 138. The ego must yield (slow down and pass behind it) or pass in front.
name: exp04_crossing
description: dynamic, perpendicular crossing at the A2 / cross-aisle junction
ego_start: 2.8 10.3 0.0
ego_goal: 21.0 10.3 0.0
ego_route: 4.0 10.45, 20.0 10.45   # reference line clear of B6 and B5
map: ../maps/warehouse.yaml
seed: 4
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
gps_rate: 2
gps_sigma_position: 0.1
gps_sigma_yaw: 0.02

object:
  id: 1
  behaviour: path
  radius: 0.3
  height: 0.6
  speed: 0.4
  start_delay: 0.0
  waypoints: 15.3 13.6, 12.8 13.6, 12.8 2.0
