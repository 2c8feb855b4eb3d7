frontend: {"map.cell_size_m": -5}
