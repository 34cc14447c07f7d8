# For the IPA floor plans (ipa_room_segmentation test maps, 0.05 m per pixel): their
# doorways are drawn up to about 1.2 m wide, wider than the office doors the default
# doorway length (lambda = 1.0 m, paper section 3) is meant for.
sensor: scanner360
rooms:
  doorway_m: 1.3
