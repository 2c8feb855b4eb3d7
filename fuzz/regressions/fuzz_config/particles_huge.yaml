--set
frontend.particles=10000000
frontend.particles=99999999999999999999
