# A one-camera arena (docs/arena.md): a small table arena, 1.6 m × 1.1 m, filmed by one camera 1.45 m
# above it (a webcam with camera:=video, or a GigE camera). Nothing else to configure: the launch
# files, the fusion and the tools read their single camera from here.
area_size: [1.6, 1.1]
cameras:
  - name: table
    record_video: true
    video: /dev/video0
    sim:
      position: [0.01, 0.02, 1.45]
      yaw: 0.0120
      tilt: [0.0140, -0.0105]
      lens: package://tycho_sim/config/camera_0_calibration.yaml
