# No shield: the raw action set A.
enabled: false
