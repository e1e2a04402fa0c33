# run the foam stage (and, through the cache, everything upstream of it)
name: foam
