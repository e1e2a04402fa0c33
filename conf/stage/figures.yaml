# run the figures stage (and, through the cache, everything upstream of it)
name: figures
