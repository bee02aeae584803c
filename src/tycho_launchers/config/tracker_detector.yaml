# ArUco detection settings the launch files give the trackers (private parameters of each tracker).
# The tracker's built-in defaults are the original Tycho's; these changes suit the arena's small
# markers (16 px on camera 2, 20 px on cameras 0 and 1), measured on the simulated arena:
# - minMarkerPerimeterRate 0.03 → 0.015: a 16 px marker turned near 45° has fewer contour pixels than
#   0.03 × 1620 px and was never detected;
# - perspectiveRemovePixelPerCell 5 → 8 and perspectiveRemoveIgnoredMarginPerCell 0.13 → 0.25:
#   steadier bit reading at 2.6 px per cell (half the misses of camera 2 on the default preset);
# - cornerRefinementWinSize 5 → 2 (and, on OpenCV ≥ 4.8, relativeCornerRefinmentWinSize 0.3 → 1.0):
#   the sub-pixel window must stay inside the tag's 2 px white margin, else corners move by ~1 px.
# Older OpenCV versions without relativeCornerRefinmentWinSize ignore it (with a warning).
minMarkerPerimeterRate: 0.015
perspectiveRemovePixelPerCell: 8
perspectiveRemoveIgnoredMarginPerCell: 0.25
cornerRefinementWinSize: 2
relativeCornerRefinmentWinSize: 1.0
# Not an OpenCV field: corners from lines fitted to each marker's four edges (tycho_tracker.edges),
# about ten times closer to the truth than OpenCV's refinement on these markers.
edge_refinement: true
