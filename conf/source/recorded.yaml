# Draw figures and tables from the recorded MCAP runs under dir.
kind: recorded
dir: data/recorded
