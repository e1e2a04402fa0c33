# Four actions uniformly spread on the safe interval (literal Algorithm 2, line 2).
defaults: [paper]
safe_set: uniform
