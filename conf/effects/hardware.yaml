# Actuation delay, backlash, friction and tracker effects at their documented defaults
# (docs/models.md); individual values can be overridden through params, e.g.
#   effects.params.noise_mm=0.05
enabled: true
params: {}
