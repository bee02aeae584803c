image_width: 1620
image_height: 1220
camera_name: camera_2
camera_matrix:
  rows: 3
  cols: 3
  data: [1200.0, 0.0, 809.8, 0.0, 1201.2, 609.1, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.287, 0.0951, 0.00018, 0.00011, -0.0131]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [1200.0, 0.0, 809.8, 0.0, 0.0, 1200.0, 609.1, 0.0, 0.0, 0.0, 1.0, 0.0]
