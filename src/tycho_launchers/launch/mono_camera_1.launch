<launch>
  <!-- Camera 1 (side, lower, rotated 90°). Set ip and guid from Vimba Viewer, exposure for
       the arena's light; the intrinsics come from config/camera_1_calibration.yaml, made with
       camera_calibration (report §2.2). -->
  <arg name="exposure" default="32000" doc="µs"/>
  <include file="$(find tycho_launchers)/launch/mono_camera.launch">
    <arg name="ip" value="192.168.1.122"/>
    <arg name="guid" value="02-2151A-16354"/>
    <arg name="frame_id" value="camera_1"/>
    <arg name="camera_info_url" value="file://$(find tycho_launchers)/config/camera_1_calibration.yaml"/>
    <arg name="iris_mode" value="Continuous"/>
    <arg name="exposure" value="$(arg exposure)"/>
  </include>
</launch>
