# For the IPA floor plans (ipa_room_segmentation test maps, 0.05 m per pixel): their
# doorways are drawn up to about 1.2 m wide, wider than the office doors the default
# doorway length (lambda = 1.0 m, paper section 3) is meant for. A wall line fitted to
# 5 cm pixels may end a pixel or two past the wall it meets, so the walk lets the next
# line start up to 0.1 m behind the current one (default 0.06 m, half a thin wall). A gap
# of up to 1.8 m (a double door, two 0.9 m leaves) between two collinear walls is a door
# too (default off: lambda alone, as in the paper).
sensor: scanner360
rooms:
  doorway_m: 1.3
  max_outside_m: 0.1
  collinear_door_m: 1.8
