# run the shield_sweep stage (and, through the cache, everything upstream of it)
name: shield_sweep
