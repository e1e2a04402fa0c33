# What honestly does not reproduce on the twin, and why (measured; see README, Results).
# Number entries: {experiment, condition, metric, reason}; fields are shell-style patterns.
# Claim entries: {claim: <start of the claim's text>, reason}.
# Each reason names the reading (docs/readings.md) or the assumption (docs/models.md) it
# depends on; figures/robustness.csv shows how each claim moves with each assumption.
# The tables show these reasons; tests/test_paper.py skips the listed items with them.

- experiment: payload
  condition: "*/kmoc"
  metric: rms
  reason: >-
    reading of KMOC (readings item 9): closed loop on the measured tip with gain 1 it
    settles at the tracker noise floor (0.19 mm on the twin, paper 0.53-0.68 mm); a 30 g
    payload bends the Jacobian (fig_jacobian: 9 % mean error) but not the fixed point. The
    open-loop reading (kmoc_open, beside it) misses by 2.2-2.3 mm, 3-4x the paper: the
    paper's KMOC lies between the two readings

- experiment: nitinol
  condition: "*/kmoc"
  metric: rms
  reason: >-
    reading of KMOC (readings item 9) on the tube (models.md, nitinol; the map's
    nitinol_E_MPa points, 40 and 60 GPa, flip no nitinol claim): closed loop on the measured tip it follows the circle at the tracker
    noise floor (0.22 mm, paper 1.22 mm) but loses the square at its right edge, where
    the tube's cross-axis cable coupling turns the CC Jacobian's direction, and runs off
    to (10.5, 11) mm (7.0 mm, paper 2.14 mm); the open-loop CC inverse misses both by
    3.9-4.0 mm. Both paths lie in the tube's verified reach at 10 g (readings item 8)

- claim: "MADQN beats KMOC: nitinol circle"
  reason: >-
    reading of KMOC (readings item 9): closed loop on the measured tip at gain 1, KMOC
    holds the circle at the tracker noise floor (0.22 mm) while MADQN's discrete 0.1 mm
    steps leave 0.35 mm; on the square it loses the path (7.0 mm), and the open-loop
    reading misses both by 3.9-4.0 mm (next claims). It fails at every point of the map
    (figures/robustness.csv), by 0.24-0.26 mm

- claim: "sim_train: MADQN converges"
  reason: >-
    readings items 2 and 4 (8-output single agent; convergence by the mean error of the
    episode's last 10 steps): on the CC lattice no action leaves an axis still for MADQN,
    so at the target it alternates between the one lattice point within 0.25 mm and its
    neighbours (0.34 mm and more), ending 90 % of episodes 91-100 early but with a tail
    error of 0.41 mm; the single agent can hold one axis and settles at 0.32 mm. The
    paper's "stabilized around episodes 60-70" is read off its reward curves (Fig. 5).
    Map: fails at every point, the consecutive termination reading included

- claim: "sim_train: MADQN needs fewer steps"
  reason: >-
    reading item 2 (8-output single agent): holding one axis still, the single agent ends
    its episodes sooner (55 steps per episode over episodes 91-100, MADQN 71). Map: fails
    at every point

- claim: "hw_train: MADQN converges"
  reason: >-
    reading item 2 (8-output single agent) and the twin's assumptions (map): on the twin
    the single agent converges too (all seeds; tail error 0.23 mm over episodes 91-100,
    MADQN 0.22 mm), though it needs more steps (the next claim holds: 6859 against 5046)

- claim: "MADQN beats KMOC: payload"
  reason: >-
    reading of KMOC (item 9): closed loop, KMOC settles at the tracker noise floor
    (0.19 mm) while MADQN's discrete steps leave 0.27 mm; against the open-loop reading
    MADQN wins (next claims). Map: the circle fails at every point; one step of
    actuation delay (delay_steps = 1, which the paper does not state) flips the square

- claim: "shielded MADQN beats kmoc: foam"
  reason: >-
    reading of KMOC (item 9): closed loop, KMOC's continuous steps follow the foam lines
    at 0.19-0.21 mm, shielded MADQN at 0.25-0.26 mm; against the open-loop reading MADQN
    wins (1.0-1.6 mm). Map: one step of actuation delay flips both lines; on y = 12 mm a
    near-zero backlash (0.02 mm) and the stiffest foam (0.3 N/mm) flip it too
