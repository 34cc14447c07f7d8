# Exploration mode "global3d": plan next best views in the global 3D map.
# Every other parameter keeps its default in code (configs/default.yaml lists the keys).
explore:
  mode: global3d
