# run the nitinol stage (and, through the cache, everything upstream of it)
name: nitinol
