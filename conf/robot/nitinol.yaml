# The miniature nitinol notched-tube robot of Section IV-G (2.2 mm OD, 9 g).
name: nitinol
model: nitinol
params: {}
