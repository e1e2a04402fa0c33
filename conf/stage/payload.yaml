# run the payload stage (and, through the cache, everything upstream of it)
name: payload
