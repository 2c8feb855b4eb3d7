backend:
  constraint:
    pairs: 65537
    pair_spacing_rows: 32768
