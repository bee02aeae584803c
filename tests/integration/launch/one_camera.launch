<launch>
  <!-- Test fixture: camera 0's tracker and transformer, fed by the test itself (it publishes the
       rectified images: no image_proc). -->
  <arg name="calibration_dir"/>
  <arg name="search" default="regions" doc="the tracker's search: regions | full"/>
  <include ns="camera_0" file="$(find tycho_launchers)/launch/camera_pipeline.launch">
    <arg name="index" value="0"/>
    <arg name="name" value="camera_0"/>
    <arg name="camera" value="sim"/>
    <arg name="video" value=""/>
    <arg name="video_fps" value="15"/>
    <arg name="video_dir" value=""/>
    <arg name="intrinsics" value=""/>
    <arg name="compress" value="false"/>
    <arg name="camera_output" value="rectified"/>
    <arg name="crop" value="false"/>
    <arg name="calibration_dir" value="$(arg calibration_dir)"/>
    <arg name="detector_config" value="$(find tycho_launchers)/config/tracker_detector.yaml"/>
    <arg name="yaw_estimate" value="top_edge"/>
    <arg name="camera_model" value="true"/>
    <arg name="subpixel_corners" value="false"/>
    <arg name="id_confirmation" value="false"/>
    <arg name="search" value="$(arg search)"/>
  </include>
</launch>
