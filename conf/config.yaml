# Root of the pipeline configuration. Override anything from the command line, e.g.
#   python -m pipeline stage=trajectory shield=off seeds=5
#   python -m pipeline -m stage=trajectory shield.K_mm=1,1.5,2 hydra/launcher=joblib
defaults:
  - schema
  - stage: all
  - robot: nylon
  - plant: twin
  - effects: hardware
  - scene: lab
  - agent: madqn
  - agent@baseline_dqn: dqn
  - agent@baseline_kmoc: kmoc
  - shield: paper
  - source: sim
  - robustness: default
  - consistent: default
  - _self_
  - profile: paper   # paper | smoke (tiny sizes for tests); applied after this file
  - override hydra/job_logging: stdout

# Scalars and lists (seeds, episodes, targets, payloads, the shield sweep grid, ...) have
# their one default in pipeline/engine/config.py; the library's parameters in its dataclasses.
# This file holds only the path and line specifications (dicts of madqn.task keywords).

trajectory:
  paths:                     # assumption: sizes and periods (the paper gives none)
    circle: {name: circle, center_mm: [8.0, 8.0], radius_mm: 4.0, period_s: 40.0, loops: 1}
    square: {name: square, center_mm: [8.0, 8.0], side_mm: 8.0, period_s: 40.0, loops: 1}
    infinity: {name: infinity, center_mm: [8.0, 8.0], width_mm: 10.0, height_mm: 5.0,
               period_s: 40.0, loops: 1}

foam:
  lines:                     # Fig. 10(b): straight lines across the foam, 1 mm/s (assumption)
    y10: {name: line, start_mm: [-15.0, 10.0], end_mm: [15.0, 10.0], duration_s: 30.0}
    y12: {name: line, start_mm: [-15.0, 12.0], end_mm: [15.0, 12.0], duration_s: 30.0}

collision:
  path: {name: circle, center_mm: [8.0, 8.0], radius_mm: 4.0, period_s: 60.0}

nitinol:
  paths:                     # assumption: paths scaled to the miniature robot
    circle: {name: circle, center_mm: [4.0, 4.0], radius_mm: 2.5, period_s: 40.0, loops: 1}
    square: {name: square, center_mm: [4.0, 4.0], side_mm: 5.0, period_s: 40.0, loops: 1}

hydra:
  run:
    dir: .cache/hydra/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: .cache/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  output_subdir: null
  job:
    chdir: false
