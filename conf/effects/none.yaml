# Pure statics: no delay, backlash, friction or tracker noise.
enabled: false
params: {}
