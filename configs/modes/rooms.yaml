# Exploration mode "rooms": explore room by room.
# Every other parameter keeps its default in code (configs/default.yaml lists the keys).
explore:
  mode: rooms
