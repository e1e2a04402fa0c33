# run the all stage (and, through the cache, everything upstream of it)
name: all
