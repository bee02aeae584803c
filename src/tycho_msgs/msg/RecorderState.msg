# What the Tycho recorder is doing (latched on ~state).
string IDLE=idle
string STARTING=starting
string RECORDING=recording
string STOPPING=stopping
string ERROR=error
Header header          # stamp: when the recorder entered this state
string state           # one of the constants above
string[] bags          # starting/recording/stopping: the bags being written; idle: the last ones written
string reason          # why (error), or what was done (idle: closed, reindexed ...)
