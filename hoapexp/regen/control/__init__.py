"""Policies and their execution in MuJoCo: the plain replay, the exploration policies, the optimisers' closed
loop, the simulator lookahead."""
