frontend:
  particles: 10
---
frontend: {particles: -5, bogus: 1}
