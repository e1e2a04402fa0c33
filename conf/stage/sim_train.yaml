# run the sim_train stage (and, through the cache, everything upstream of it)
name: sim_train
