# run the hw_train stage (and, through the cache, everything upstream of it)
name: hw_train
