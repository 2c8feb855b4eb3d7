frontend:
  "bad[31mkey": 1
