# Algorithm 2 with the paper's K = 2 mm and beta = 0.1 and the 0.05 mm floor.
enabled: true
K_mm: 2.0
beta: 0.1
min_boundary_mm: 0.05
distance: euclidean   # assumption: the text says the Euclidean distance
safe_set: scaled      # assumption: A scaled, equal to A at |delta| = K
