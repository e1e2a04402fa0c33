"""Robot models: constant curvature, the flexure-chain hardware twin, the nitinol notched tube."""
