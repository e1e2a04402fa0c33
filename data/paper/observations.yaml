# The paper's numbers that depend only on the robot and its baseline, for the history
# match of the twin (docs/readings.md item 21; pipeline/results/consistent_match.py reads
# this file and nothing else of the paper's numbers). Only the baseline's numbers enter.
#
#   z_mm:     the reported RMS tracking error of KMOC (one run on the real robot), mm
#   section, figure, quote: where the paper reports it (seed-paper.tex)
#   reported: its entry in data/paper/reported.yaml (the same number, checked by a test)
#   stage, condition: where the twin's KMOC run of the same experiment is made
#
# Tolerances, one standard deviation each, as a fraction of z (fixed before any wave ran):
#   sd_obs_frac:  the observation's own uncertainty beyond the run-to-run spread the twin's
#                 seeds already give (s^2 (1 + 1/n) in the denominator): one run on a real
#                 robot, whose repetition the paper does not report, moves with what the
#                 twin's seeds hold fixed (the payload re-hung, the markers re-registered,
#                 the cables re-tensioned and relaxed between runs, the path's start);
#                 0.10 z. The number's rounding to 0.01 mm (sd 0.003 mm) is inside it.
#   sd_disc_frac: the model discrepancy, what no value of the inputs can make the twin do:
#                 the quasi-static chain (no inertia, no viscoelastic creep or hysteresis
#                 of PA12), capstan friction as a stiffness factor rather than a
#                 direction-dependent loss (docs/models.md, Assumptions), a point-mass
#                 payload; 0.15 z for the nylon twin. The tube's superelastic flag with one
#                 tangent and straight plateaus and its geometry taken from a cited robot
#                 (readings item 8): 0.20 z.
# var_obs = (sd_obs_frac z)^2, var_disc = (sd_disc_frac z)^2 in mm^2.
observations:
  - id: payload_circle_kmoc
    z_mm: 0.68
    section: IV-D
    figure: 9(a)
    quote: "better than KMOC (RSME=0.68~mm for the circle trajectory and RSME=0.53~mm for the square trajectory)"
    reported: payload.trajectory_30g.kmoc.circle
    stage: payload
    condition: circle/kmoc (30 g)
    sd_obs_frac: 0.10
    sd_disc_frac: 0.15
  - id: payload_square_kmoc
    z_mm: 0.53
    section: IV-D
    figure: 9(b)
    quote: "better than KMOC (RSME=0.68~mm for the circle trajectory and RSME=0.53~mm for the square trajectory)"
    reported: payload.trajectory_30g.kmoc.square
    stage: payload
    condition: square/kmoc (30 g)
    sd_obs_frac: 0.10
    sd_disc_frac: 0.15
  - id: nitinol_circle_kmoc
    z_mm: 1.22
    section: IV-G
    figure: 12(a)
    quote: "circle: 1.22~mm, square: 2.14~mm"
    reported: nitinol.kmoc.circle
    stage: nitinol
    condition: circle/kmoc (10 g)
    sd_obs_frac: 0.10
    sd_disc_frac: 0.20
  - id: nitinol_square_kmoc
    z_mm: 2.14
    section: IV-G
    figure: 12(b)
    quote: "circle: 1.22~mm, square: 2.14~mm"
    reported: nitinol.kmoc.square
    stage: nitinol
    condition: square/kmoc (10 g)
    sd_obs_frac: 0.10
    sd_disc_frac: 0.20
