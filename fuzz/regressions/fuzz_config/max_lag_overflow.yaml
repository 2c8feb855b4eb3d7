backend:
  constraint:
    max_lag_rows: 2147483647
