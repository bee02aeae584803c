image_width: 1620
image_height: 1220
camera_name: camera_0
camera_matrix:
  rows: 3
  cols: 3
  data: [1201.6, 0.0, 812.4, 0.0, 1202.9, 607.9, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.281, 0.0912, 0.00021, -0.00016, -0.0118]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [1201.6, 0.0, 812.4, 0.0, 0.0, 1201.6, 607.9, 0.0, 0.0, 0.0, 1.0, 0.0]
