# The ideal constant-curvature model: no loads, no effects (sanity runs).
kind: cc
