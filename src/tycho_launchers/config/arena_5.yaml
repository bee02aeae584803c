# A five-camera arena (docs/arena.md): the report's direction for more cameras. One camera high in the
# centre sees the whole 3 m × 3 m area; four lower side cameras, one above each quarter and turned
# towards it, see their quarter with 25 % more pixels per tag and overlap each other by about a
# metre. Every point is seen by the centre camera and at least one side camera, so any one camera
# can be lost. The simulated cameras borrow the three lenses of the shipped arena.
area_size: [3.0, 3.0]
cameras:
  - name: centre
    record_video: true
    vimba: {ip: 192.168.1.130, guid: 02-2151A-16360}
    sim:
      position: [0.02, -0.01, 3.35]
      yaw: 0.0105
      tilt: [-0.0035, -0.0122]
      lens: package://tycho_sim/config/camera_2_calibration.yaml
  - name: north_east
    vimba: {ip: 192.168.1.131, guid: 02-2151A-16361}
    sim:
      position: [0.74, 0.76, 2.05]
      yaw: 0.0091
      tilt: [0.0122, -0.0177]
      lens: package://tycho_sim/config/camera_0_calibration.yaml
  - name: north_west
    vimba: {ip: 192.168.1.132, guid: 02-2151A-16362}
    sim:
      position: [-0.76, 0.75, 2.05]
      yaw: 1.5790
      tilt: [-0.0209, 0.0105]
      lens: package://tycho_sim/config/camera_1_calibration.yaml
  - name: south_west
    vimba: {ip: 192.168.1.133, guid: 02-2151A-16363}
    sim:
      position: [-0.75, -0.74, 2.05]
      yaw: 3.1302
      tilt: [0.0087, 0.0244]
      lens: package://tycho_sim/config/camera_0_calibration.yaml
  - name: south_east
    vimba: {ip: 192.168.1.134, guid: 02-2151A-16364}
    sim:
      position: [0.76, -0.76, 2.05]
      yaw: -1.5603
      tilt: [-0.0140, -0.0157]
      lens: package://tycho_sim/config/camera_1_calibration.yaml
