--set
a..b=1
.a=2
frontend.=3
