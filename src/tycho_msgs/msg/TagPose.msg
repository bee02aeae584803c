# One tag's planar pose seen by one camera, in the arena frame (the TagPoses header's frame_id).
uint32 id
float64 x                 # m
float64 y                 # m
float64 yaw               # rad, direction of the printed tag's top edge (left to right)
float64[9] covariance     # row-major 3 x 3 of (x, y, yaw)
