# Each agent shields on its own axis error (the other reading of Algorithm 2).
defaults: [paper]
distance: own_axis
