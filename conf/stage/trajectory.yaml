# run the trajectory stage (and, through the cache, everything upstream of it)
name: trajectory
