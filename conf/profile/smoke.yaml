# @package _global_
# A seconds-long end-to-end run of every stage with tiny experiment sizes, for tests
# and for trying the pipeline out. Its numbers mean nothing.
seeds: 2
sim_train: {episodes: 2}
hw_train: {episodes: 2}
trajectory:
  lead_in_steps: 5
  paths:
    circle: {loops: 0.05}
    square: {loops: 0.05}
    infinity: {loops: 0.05}
payload: {episodes: 1}
foam:
  repeats: 1
  lines:
    y10: {duration_s: 2.0}
    y12: {duration_s: 2.0}
collision: {duration_s: 6.0, contacts_s: [[1.0, 2.0], [4.0, 1.0]]}
nitinol:
  train_episodes: 1
  lead_in_steps: 5
  paths:
    circle: {loops: 0.05}
    square: {loops: 0.05}
shield_sweep: {K_mm: [1.0, 2.0], beta: [0.1]}
consistent: {points_per_wave: 4, max_waves: 2, members: 2}
dynamics: {duration_s: 1.0}
