frontend:
  map:
    cell_size_m: 1e-7
