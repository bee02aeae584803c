# ArUco detection settings the launch files give the trackers (private parameters of each tracker).
# The tracker's built-in defaults are the original Tycho's; these changes suit the arena's small
# markers (16 px on camera 2, 20 px on cameras 0 and 1), measured on the simulated arena:
# - minMarkerPerimeterRate 0.03 → 0.015: a 16 px marker turned near 45° has fewer contour pixels than
#   0.03 × 1620 px and was never detected;
# - perspectiveRemovePixelPerCell 5 → 4 and perspectiveRemoveIgnoredMarginPerCell 0.13 → 0.25, and
#   errorCorrectionRate 0.6 → 1.0 (DICT_4X4_50 corrects one wrong bit then; at 0.6 it corrects none):
#   the cells of a 16 px marker are 2.7 px wide, and after the Bayer mosaic, the lens and image_proc's
#   resampling their bits often read one wrong. On the realistic chain (default preset, 20 robots, 6
#   frames of each of the shipped arena's cameras) 85.0 % of the tags in view were found with 8 px per
#   cell and no correction, 98.0 % with these values, no ID misread; on images drawn rectified 99.3 % →
#   100 %;
# - cornerRefinementWinSize 5 → 2 (and, on OpenCV ≥ 4.8, relativeCornerRefinmentWinSize 0.3 → 1.0):
#   the sub-pixel window must stay inside the tag's 2 px white margin, else corners move by ~1 px.
# Older OpenCV versions without relativeCornerRefinmentWinSize ignore it (with a warning).
minMarkerPerimeterRate: 0.015
perspectiveRemovePixelPerCell: 4
perspectiveRemoveIgnoredMarginPerCell: 0.25
errorCorrectionRate: 1.0
cornerRefinementWinSize: 2
relativeCornerRefinmentWinSize: 1.0
# Not an OpenCV field: corners from lines fitted to each marker's four edges (tycho_tracker.edges),
# about ten times closer to the truth than OpenCV's refinement on these markers.
edge_refinement: true
