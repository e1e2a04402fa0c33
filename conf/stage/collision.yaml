# run the collision stage (and, through the cache, everything upstream of it)
name: collision
