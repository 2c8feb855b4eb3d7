"frontend.particles": 7
