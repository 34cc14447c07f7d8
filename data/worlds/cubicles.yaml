# Lab cubicles: five 3 m x 4 m cubicles whose whole front is open onto a 2 m corridor
# (0.4 m wall stubs at their corners; no door, so no loop of walls closes them for
# Algorithm 1), and two offices with 0.9 m doors across the corridor; a table in each
# cubicle. The room detector beyond Algorithm 1 (stages/grid_rooms.h) is what finds the
# cubicles. The robot starts in the corridor. Format: sim/world_yaml.cc.
name: cubicles
wall_height_m: 2.6
wall_thickness_m: 0.12
start: [1.0, 5.0, 0.0]
walls:
  - points: [[0, 0], [15, 0], [15, 10], [0, 10]]
    closed: true
  # the cubicles' side walls, x = 3, 6, 9, 12, from the back wall to the corridor
  - points: [[3, 0], [3, 4]]
  - points: [[6, 0], [6, 4]]
  - points: [[9, 0], [9, 4]]
  - points: [[12, 0], [12, 4]]
  # stubs along the corridor's edge y = 4, 0.4 m to each side of every side wall
  - points: [[0, 4], [0.4, 4]]
  - points: [[2.6, 4], [3.4, 4]]
  - points: [[5.6, 4], [6.4, 4]]
  - points: [[8.6, 4], [9.4, 4]]
  - points: [[11.6, 4], [12.4, 4]]
  - points: [[14.6, 4], [15, 4]]
  # the offices across the corridor: wall y = 6 with doors, split at x = 7.5
  - points: [[0, 6], [15, 6]]
  - points: [[7.5, 6], [7.5, 10]]
doors:
  - {center: [3.0, 6.0], width_m: 0.9}
  - {center: [11.0, 6.0], width_m: 0.9}
furniture:
  - {type: table, center: [1.5, 1.2], size: [1.4, 0.8], height_m: 0.75}
  - {type: table, center: [4.5, 1.2], size: [1.4, 0.8], height_m: 0.75}
  - {type: table, center: [7.5, 1.2], size: [1.4, 0.8], height_m: 0.75}
  - {type: table, center: [10.5, 1.2], size: [1.4, 0.8], height_m: 0.75}
  - {type: table, center: [13.5, 1.2], size: [1.4, 0.8], height_m: 0.75}
  - {type: wardrobe, center: [0.5, 9.4], size: [0.8, 0.6, 2.0]}
rooms:
  - {name: C1, box: [0, 0, 3, 4]}
  - {name: C2, box: [3, 0, 6, 4]}
  - {name: C3, box: [6, 0, 9, 4]}
  - {name: C4, box: [9, 0, 12, 4]}
  - {name: C5, box: [12, 0, 15, 4]}
  - {name: corridor, box: [0, 4, 15, 6]}
  - {name: O1, box: [0, 6, 7.5, 10]}
  - {name: O2, box: [7.5, 6, 15, 10]}
