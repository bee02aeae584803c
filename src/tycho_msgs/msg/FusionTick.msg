# The camera frames the built-in fusion took at one of its ticks, published on fusion/ticks at every
# tick and recorded in the summary bag: re-processing the experiment fuses each frame at the same tick,
# and so gives the same poses.
Header header      # stamp: the tick's time (the fusion's clock)
string[] cameras   # per frame taken: its camera's namespace (camera_0)
time[] stamps      # per frame taken: its stamp
