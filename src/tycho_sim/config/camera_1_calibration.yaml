image_width: 1620
image_height: 1220
camera_name: camera_1
camera_matrix:
  rows: 3
  cols: 3
  data: [1198.3, 0.0, 806.7, 0.0, 1197.1, 611.2, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.274, 0.0867, -0.00013, 0.00024, -0.0105]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [1198.3, 0.0, 806.7, 0.0, 0.0, 1198.3, 611.2, 0.0, 0.0, 0.0, 1.0, 0.0]
