# The simulated arena (report §3.2, Figure 2). World frame: on the floor, origin at the centre of the
# tracking area, x along its length, z up. Camera 2 hangs high in the centre and sees the whole area;
# cameras 0 and 1 hang lower on either side, rotated by 90°, each covering one half with overlap.
# position: camera centre in the world, metres; yaw: direction of the image x axis in the world, rad;
# tilt: rad, the camera tipped about its own image x axis, then its image y axis, as hand-mounted
# cameras are (1.4°–1.9° off the vertical here; omitted: straight down). Their lenses (K, distortion D) and rectified
# cameras (P) are the camera_info files next to this one.
area_size: [3.0, 3.0]
cameras:
  - name: camera_0
    calibration: camera_0_calibration.yaml
    position: [-0.75, 0.01, 2.52]
    yaw: 1.5883
    tilt: [0.0105, 0.0227]
  - name: camera_1
    calibration: camera_1_calibration.yaml
    position: [0.76, -0.015, 2.52]
    yaw: -1.5828
    tilt: [-0.0314, 0.0087]
  - name: camera_2
    calibration: camera_2_calibration.yaml
    position: [0.02, -0.01, 3.20]
    yaw: 0.0105
    tilt: [-0.0035, -0.0262]
