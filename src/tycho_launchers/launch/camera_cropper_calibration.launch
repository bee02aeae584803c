<launch>
  <!-- One camera during the cropper calibration, started by the cameras node
       (cropper_calibration.launch) inside the camera's namespace: the camera (camera_source.launch,
       or the Vimba driver and its image_proc beside this) → the calibrator's window, which shows the
       rectified image. -->
  <arg name="index" doc="the camera's place in the arena description (0, 1, ...)"/>
  <arg name="name" doc="the camera's name in the arena description: its namespace and file names"/>
  <arg name="video" doc="video: this camera's video file or webcam"/>
  <arg name="intrinsics" doc="camera_calibration's file of this camera"/>
  <arg name="camera" doc="vimba | sim"/>
  <arg name="ratio" doc="display scale of the image"/>
  <arg name="crop_dir" doc="where NAME_cropper.yaml is written"/>
  <arg name="camera_output" default="raw" doc="sim: raw (through image_proc) | rectified"/>

  <include file="$(find tycho_launchers)/launch/camera_source.launch" pass_all_args="true"/>
  <node pkg="tycho_cropper" type="calibrator" name="calibrator" output="screen" clear_params="true">
    <param name="ratio" value="$(arg ratio)"/>
    <param name="index" value="$(arg index)"/>
    <param name="output_file" value="$(arg crop_dir)/$(arg name)_cropper.yaml"/>
  </node>
</launch>
