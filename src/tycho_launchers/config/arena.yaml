# The arena's cameras (docs/arena.md): the one list every launch file and tool reads. This is the
# IRIDIA arena of the report: camera 2 high in the centre sees the whole 3 m × 3 m area; cameras 0 and
# 1 hang lower on either side, rotated by 90°, each covering one half with overlap.
#   name:       the camera's namespace (/camera_0/...) and its optical frame in tf
#   vimba:      arguments of mono_camera.launch for the Allied Vision camera (Vimba Viewer shows ip
#               and guid; exposure in µs for the arena's light)
#   video:      (camera:=video) a video file or a webcam for this camera; the videos:= argument overrides
#   intrinsics: camera_calibration's file of this camera, relative to this file (default
#               <name>_calibration.yaml)
#   sim:        the simulated camera: position of its centre in the world (m), yaw of the image x axis
#               (rad), tilt about its image x then y axis (rad; hand-mounted cameras are off vertical
#               by a degree or two), and its lens (camera_info file)
#   record_video: the recorder's video bag holds this camera's images (the original's: camera 2)
area_size: [3.0, 3.0]
cameras:
  - name: camera_0
    vimba: {ip: 192.168.1.198, guid: 02-2151A-16353, iris_mode: Disabled}
    sim:
      position: [-0.75, 0.01, 2.52]
      yaw: 1.5883
      tilt: [0.0105, 0.0227]
      lens: package://tycho_sim/config/camera_0_calibration.yaml
  - name: camera_1
    vimba: {ip: 192.168.1.122, guid: 02-2151A-16354}
    sim:
      position: [0.76, -0.015, 2.52]
      yaw: -1.5828
      tilt: [-0.0314, 0.0087]
      lens: package://tycho_sim/config/camera_1_calibration.yaml
  - name: camera_2
    record_video: true
    vimba: {ip: 192.168.1.123, guid: 02-2151A-16355}
    sim:
      position: [0.02, -0.01, 3.20]
      yaw: 0.0105
      tilt: [-0.0035, -0.0262]
      lens: package://tycho_sim/config/camera_2_calibration.yaml
