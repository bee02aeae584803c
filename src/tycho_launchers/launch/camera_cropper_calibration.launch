<launch>
  <!-- One camera during the cropper calibration, included by cropper_calibration.launch inside
       namespace camera_<index>: the camera (camera_source.launch: driver and image_proc) → the
       calibrator's window, which shows the rectified image. -->
  <arg name="index" doc="camera index: 0, 1 or 2"/>
  <arg name="camera" doc="vimba | sim"/>
  <arg name="ratio" doc="display scale of the image"/>
  <arg name="crop_dir" doc="where camera_INDEX_cropper.yaml is written"/>
  <arg name="camera_output" default="raw" doc="sim: raw (through image_proc) | rectified"/>

  <include file="$(find tycho_launchers)/launch/camera_source.launch" pass_all_args="true"/>
  <node pkg="tycho_cropper" type="calibrator" name="calibrator" output="screen" clear_params="true">
    <param name="ratio" value="$(arg ratio)"/>
    <param name="index" value="$(arg index)"/>
    <param name="output_file" value="$(arg crop_dir)/camera_$(arg index)_cropper.yaml"/>
  </node>
</launch>
