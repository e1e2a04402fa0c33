# The 3D-printed PA12 robot of the paper: 30 mm, 8 mm OD, 16 disks, 8 g (Section II-A).
name: nylon
model: twin
params: {}   # TwinPlant keyword arguments; defaults documented in docs/models.md
