# Two rooms joined by a 1.0 m door: room A is 5 m x 4 m (x 0-5), room B 4 m x 4 m
# (x 5-9); a table in A, a wardrobe in B; the robot starts in A.
# Format: sim/world_yaml.cc.
name: two_rooms
wall_height_m: 2.6
wall_thickness_m: 0.12
start: [3.0, 1.5, 0.0]
walls:
  - points: [[0, 0], [9, 0], [9, 4], [0, 4]]
    closed: true
  - points: [[5, 0], [5, 4]]
doors:
  - {center: [5.0, 2.0], width_m: 1.0}
furniture:
  - {type: table, center: [1.5, 3.0], size: [1.2, 0.8], height_m: 0.75}
  - {type: wardrobe, center: [8.6, 3.0], size: [0.6, 1.2, 2.0]}
rooms:                      # ground truth, between the wall centrelines
  - {name: A, box: [0, 0, 5, 4]}
  - {name: B, box: [5, 0, 9, 4]}
