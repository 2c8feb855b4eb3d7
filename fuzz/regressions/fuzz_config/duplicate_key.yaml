frontend:
  particles: 5
  particles: 7
