frontend:
  ? [1, 2]
  : 3
