# Compute every stage (through the cache).
kind: sim
dir: data/recorded
