"""Layer 2, the plan: every number derived from the spec, computed once in Python (time step, stiffnesses,
stage lengths, servo gains, geometry, the packing, the membrane lattice) and recorded in plan.json."""
