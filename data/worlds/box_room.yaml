# A single empty 6 m x 4 m rectangular room (inner faces of 0.12 m walls at x = 0.06,
# 5.94 and y = 0.06, 3.94); the robot starts at its centre. Format: sim/world_yaml.cc.
name: box_room
wall_height_m: 2.6
wall_thickness_m: 0.12
start: [3.0, 2.0, 0.0]
walls:
  - points: [[0, 0], [6, 0], [6, 4], [0, 4]]
    closed: true
rooms:                      # ground truth, between the wall centrelines
  - {name: room, box: [0, 0, 6, 4]}
