# The dynamic family (readings item 23): item 21's match and item 22's on the twin in
# MuJoCo, `python -m pipeline stage=consistent plant=mujoco consistent=dynamic` (make
# consistent FAMILY=dynamic; make consistent-emulated FAMILY=dynamic). Item 21's inputs
# plus the dynamic ones over the ranges docs/models.md ("The dynamic twin") committed with
# them; the capstan coefficient (item 21's capstan_mu) is read by this engine as the
# cables' friction. Its points, members and reports are kept apart from the quasi-static
# family's; its members are d<id> (item 21's reading) and de<id> (item 22's).
defaults:
  - default
  - _self_

inputs:
  damping_Nmm_s_per_rad:
    keys: [plant.dynamic.damping_Nmm_s_per_rad]
    low: 0.05
    high: 0.5
    log: true
    unit: N mm s/rad
    # docs/models.md "Numerics": the convergence test failed at the default step with the
    # lightest disks and the lowest damping and passed at the default robot; where it did
    # not look (disks lighter and damping lower than the defaults) a point runs at the
    # step it passed at the corner
    fine_step: {below: {damping_Nmm_s_per_rad: 0.2, disk_g: 0.5},
                set: {plant.dynamic.timestep_s: 1.25e-4}}
  swing_damping_Nmm_s_per_rad: {keys: [plant.dynamic.swing_damping_Nmm_s_per_rad], low: 0.0,
                                high: 0.2, unit: N mm s/rad}
  friction_N: {keys: [plant.dynamic.friction_N], low: 0.0, high: 0.2, unit: N}
  string_mm: {keys: [plant.dynamic.string_mm], low: 10.0, high: 50.0, unit: mm}

points_out: data/results/dynamic/consistent_points.jsonl
members_out: data/results/dynamic/members
member_conf: conf/member
emulated_points_out: data/results/dynamic/consistent_emulated_points.jsonl
emulated_members_out: data/results/dynamic/members_emulated
