frontend:
  particles: 3
--set
extra=&x {y: *x}
