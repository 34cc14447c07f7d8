# Exploration mode "2d": the 2D next best view of eq. 3 picks every goal.
# Every other parameter keeps its default in code (configs/default.yaml lists the keys).
explore:
  mode: 2d
