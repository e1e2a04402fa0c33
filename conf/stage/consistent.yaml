# the consistent twins (pipeline/stages/consistent.py, docs/readings.md item 21): one design
# point with consistent.wave=... consistent.index=..., a member with +member=<id>, or
# (neither) every point and member, collected into figures/consistent.csv and the rest
name: consistent
