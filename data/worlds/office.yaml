# The bundled default world: one office floor of 30 m x 18 m (outer wall centreline),
# walls 2.6 m high and 0.12 m thick, a 2 m wide corridor along x (y 8-10) with the start
# in it, twelve rooms and full-height doorways (no lintels) 0.9-1.2 m wide.
# Format: sim/world_yaml.cc. Rooms (x range, y range; centrelines):
#   south  S1 meeting room     0-6  x 0-8     6 x 8
#          S2 storage          6-9  x 5-8     3 x 3
#          S3 L-shaped office  6-13 x 0-5  +  9-13 x 5-8   (47 m2)
#          S4 office          13-17 x 0-8     4 x 8
#          S5 open-plan       17-30 x 0-8    13 x 8   (two doors to the corridor)
#   north  N1 conference       0-8  x 10-18   8 x 8
#          N2 kitchenette      8-12 x 10-13   4 x 3
#          N3 office (via N2)  8-12 x 13-18   4 x 5
#          N4 lab             12-19 x 10-18   7 x 8
#          N5 office          19-25 x 10-15   6 x 5
#          N6 archive (via N5) 19-25 x 15-18  6 x 3
#          N7 office          25-30 x 10-18   5 x 8
# S1 and S3 are also joined by a door, so the south-west is a loop.
name: office
wall_height_m: 2.6
wall_thickness_m: 0.12
floor: true
ceiling: true
start: [14.0, 9.0, 0.0]

walls:
  - points: [[0, 0], [30, 0], [30, 18], [0, 18]]   # outer wall, closed
    closed: true
  - points: [[0, 8], [30, 8]]                       # corridor, south side
  - points: [[0, 10], [30, 10]]                     # corridor, north side
  - points: [[6, 0], [6, 8]]                        # S1 | S2, S3
  - points: [[6, 5], [9, 5], [9, 8]]                # storage S2 inside the L of S3
  - points: [[13, 0], [13, 8]]                      # S3 | S4
  - points: [[17, 0], [17, 8]]                      # S4 | S5
  - points: [[8, 10], [8, 18]]                      # N1 | N2, N3
  - points: [[8, 13], [12, 13]]                     # N2 | N3
  - points: [[12, 10], [12, 18]]                    # N2, N3 | N4
  - points: [[19, 10], [19, 18]]                    # N4 | N5, N6
  - points: [[19, 15], [25, 15]]                    # N5 | N6
  - points: [[25, 10], [25, 18]]                    # N5, N6 | N7

doors:
  # corridor, south side
  - {center: [3.0, 8.0], width_m: 0.9}     # S1
  - {center: [7.5, 8.0], width_m: 0.9}     # S2 storage
  - {center: [11.0, 8.0], width_m: 0.9}    # S3 L-shaped
  - {center: [15.0, 8.0], width_m: 0.9}    # S4
  - {center: [20.0, 8.0], width_m: 0.9}    # S5 open-plan, west
  - {center: [27.0, 8.0], width_m: 0.9}    # S5 open-plan, east
  # corridor, north side
  - {center: [4.0, 10.0], width_m: 0.9}    # N1
  - {center: [10.0, 10.0], width_m: 0.9}   # N2 kitchenette
  - {center: [15.5, 10.0], width_m: 0.9}   # N4 lab
  - {center: [22.0, 10.0], width_m: 0.9}   # N5
  - {center: [27.5, 10.0], width_m: 0.9}   # N7
  # between rooms
  - {center: [6.0, 2.5], width_m: 0.9}     # S1 - S3
  - {center: [10.0, 13.0], width_m: 0.9}   # N2 - N3
  - {center: [22.0, 15.0], width_m: 0.9}   # N5 - N6

furniture:
  # S1 meeting room: a table for six, a wardrobe on the west wall
  - {type: table, center: [3.0, 3.5], size: [2.4, 1.2]}
  - {type: chair, center: [2.2, 2.45], yaw_deg: 90}
  - {type: chair, center: [3.8, 2.45], yaw_deg: 90}
  - {type: chair, center: [2.2, 4.55], yaw_deg: -90}
  - {type: chair, center: [3.8, 4.55], yaw_deg: -90}
  - {type: wardrobe, center: [0.4, 6.5], size: [0.6, 1.2, 2.0]}
  # S2 storage: shelves along the south wall, a crate
  - {type: wardrobe, center: [7.5, 5.4], size: [1.6, 0.6, 2.0]}
  - {type: box, center: [6.4, 7.0], size: [0.6, 0.6, 0.8]}
  # S3 L-shaped office: two desks on the south wall, a cabinet, a box
  - {type: table, center: [8.5, 1.0], size: [1.6, 0.8]}
  - {type: chair, center: [8.5, 1.8], yaw_deg: -90}
  - {type: table, center: [11.5, 1.0], size: [1.6, 0.8]}
  - {type: chair, center: [11.5, 1.8], yaw_deg: -90}
  - {type: wardrobe, center: [12.6, 6.5], size: [0.6, 1.2, 2.0]}
  - {type: box, center: [7.0, 4.4], size: [0.8, 0.6, 0.6]}
  # S4 office: one table with two chairs, a wardrobe on the east wall
  - {type: table, center: [15.0, 2.0], size: [2.0, 1.0]}
  - {type: chair, center: [14.5, 1.05], yaw_deg: 90}
  - {type: chair, center: [15.5, 2.95], yaw_deg: -90}
  - {type: wardrobe, center: [16.6, 5.5], size: [0.6, 1.0, 2.0]}
  # S5 open-plan: two rows of three desks, cabinets, a printer, a box
  - {type: table, center: [20.0, 2.0], size: [1.6, 0.8]}
  - {type: table, center: [23.0, 2.0], size: [1.6, 0.8]}
  - {type: table, center: [26.0, 2.0], size: [1.6, 0.8]}
  - {type: chair, center: [20.0, 2.75], yaw_deg: -90}
  - {type: chair, center: [23.0, 2.75], yaw_deg: -90}
  - {type: chair, center: [26.0, 2.75], yaw_deg: -90}
  - {type: table, center: [20.0, 5.2], size: [1.6, 0.8]}
  - {type: table, center: [23.0, 5.2], size: [1.6, 0.8]}
  - {type: table, center: [26.0, 5.2], size: [1.6, 0.8]}
  - {type: chair, center: [20.0, 4.35], yaw_deg: 90}
  - {type: chair, center: [23.0, 4.35], yaw_deg: 90}
  - {type: chair, center: [26.0, 4.35], yaw_deg: 90}
  - {type: wardrobe, center: [29.6, 2.0], size: [0.6, 1.2, 2.0]}
  - {type: wardrobe, center: [29.6, 4.0], size: [0.6, 1.2, 2.0]}
  - {type: box, center: [28.8, 7.2], size: [0.8, 0.6, 1.0]}
  - {type: box, center: [17.6, 1.0], size: [0.8, 0.8, 1.0]}
  # N1 conference: a long table with six chairs, a wardrobe, a box
  - {type: table, center: [4.0, 14.5], size: [3.0, 1.4]}
  - {type: chair, center: [3.0, 13.35], yaw_deg: 90}
  - {type: chair, center: [4.0, 13.35], yaw_deg: 90}
  - {type: chair, center: [5.0, 13.35], yaw_deg: 90}
  - {type: chair, center: [3.0, 15.65], yaw_deg: -90}
  - {type: chair, center: [4.0, 15.65], yaw_deg: -90}
  - {type: chair, center: [5.0, 15.65], yaw_deg: -90}
  - {type: wardrobe, center: [0.4, 17.0], size: [0.6, 1.2, 2.0]}
  - {type: box, center: [7.5, 17.5], size: [0.6, 0.6, 0.9]}
  # N2 kitchenette: a counter on the west wall, a small table
  - {type: box, center: [8.4, 11.5], size: [0.6, 1.6, 0.9]}
  - {type: table, center: [11.3, 11.5], size: [0.8, 0.8]}
  # N3 office: a desk, a chair, a wardrobe on the east wall
  - {type: table, center: [10.0, 16.8], size: [1.6, 0.8]}
  - {type: chair, center: [10.0, 15.95], yaw_deg: 90}
  - {type: wardrobe, center: [11.6, 15.0], size: [0.6, 1.0, 2.0]}
  # N4 lab: two desks on the north wall, a cabinet on the west wall, a box
  - {type: table, center: [14.0, 16.5], size: [1.6, 0.8]}
  - {type: table, center: [17.0, 16.5], size: [1.6, 0.8]}
  - {type: chair, center: [14.0, 15.65], yaw_deg: 90}
  - {type: chair, center: [17.0, 15.65], yaw_deg: 90}
  - {type: wardrobe, center: [12.4, 12.5], size: [0.6, 1.2, 2.0]}
  - {type: box, center: [18.5, 11.0], size: [0.6, 0.6, 0.6]}
  # N5 office (the way to N6 runs along x = 22): a table, a chair, a box
  - {type: table, center: [20.5, 12.5], size: [1.2, 1.6]}
  - {type: chair, center: [19.5, 12.5], yaw_deg: 0}
  - {type: box, center: [24.5, 11.0], size: [0.6, 0.8, 0.8]}
  # N6 archive: shelves along the north wall, a box
  - {type: wardrobe, center: [20.5, 17.6], size: [1.6, 0.6, 2.0]}
  - {type: wardrobe, center: [23.5, 17.6], size: [1.6, 0.6, 2.0]}
  - {type: box, center: [19.5, 16.0], size: [0.6, 0.6, 1.0]}
  # N7 office: a desk, a chair, a wardrobe on the east wall, a box
  - {type: table, center: [27.5, 16.5], size: [1.6, 0.8]}
  - {type: chair, center: [27.5, 15.65], yaw_deg: 90}
  - {type: wardrobe, center: [29.6, 12.5], size: [0.6, 1.2, 2.0]}
  - {type: box, center: [25.5, 12.0], size: [0.6, 0.6, 0.6]}
  # corridor: a cabinet at the east end
  - {type: box, center: [29.6, 9.0], size: [0.5, 1.0, 1.0]}

# Ground truth: every space between the wall centrelines above (areas add up to the
# 30 m x 18 m = 540 m2 of the floor).
rooms:
  - {name: S1, box: [0, 0, 6, 8]}                                  # meeting room, 48 m2
  - {name: S2, box: [6, 5, 9, 8]}                                  # storage, 9 m2
  - name: S3                                                       # L-shaped office, 47 m2
    polygon: [[6, 0], [13, 0], [13, 8], [9, 8], [9, 5], [6, 5]]
  - {name: S4, box: [13, 0, 17, 8]}                                # office, 32 m2
  - {name: S5, box: [17, 0, 30, 8]}                                # open-plan, 104 m2
  - {name: corridor, box: [0, 8, 30, 10]}                          # 60 m2
  - {name: N1, box: [0, 10, 8, 18]}                                # conference, 64 m2
  - {name: N2, box: [8, 10, 12, 13]}                               # kitchenette, 12 m2
  - {name: N3, box: [8, 13, 12, 18]}                               # office, 20 m2
  - {name: N4, box: [12, 10, 19, 18]}                              # lab, 56 m2
  - {name: N5, box: [19, 10, 25, 15]}                              # office, 30 m2
  - {name: N6, box: [19, 15, 25, 18]}                              # archive, 18 m2
  - {name: N7, box: [25, 10, 30, 18]}                              # office, 40 m2
