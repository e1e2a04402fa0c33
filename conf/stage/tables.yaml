# run the tables stage (and, through the cache, everything upstream of it)
name: tables
