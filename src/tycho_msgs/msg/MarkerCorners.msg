# The markers one tracker found in one image, corners at sub-pixel precision: published once per
# processed image (none found: empty lists) on tracker/marker_corners, beside the original's
# tracker/positions_stamped (whole pixels).
# header: the image's (stamp and frame_id).
Header header
# The image's size, px: every corner lies within it.
uint32 width
uint32 height
# Per marker its ID and its four corners, 8 numbers per marker: x0 y0 x1 y1 x2 y2 x3 y3 in px (image
# coordinates, pixel centres at integers: the top left pixel's centre is (0, 0)), in OpenCV's order: the printed
# marker's top left, top right, bottom right and bottom left corners.
uint32[] ids
float64[] corners
