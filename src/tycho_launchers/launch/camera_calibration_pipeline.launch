<launch>
  <!-- One camera during the transformer calibration, started by the cameras node
       (transformer_calibration.launch) inside the camera's namespace: [camera source] → tracker →
       calibrator. -->
  <arg name="index" doc="the camera's place in the arena description (0, 1, ...)"/>
  <arg name="name" doc="the camera's name in the arena description: its namespace and file names"/>
  <arg name="video" doc="video: this camera's video file or webcam"/>
  <arg name="intrinsics" doc="camera_calibration's file of this camera"/>
  <arg name="camera" doc="vimba | sim"/>
  <arg name="camera_output" default="raw" doc="sim: raw (Bayer images through image_proc) | rectified (no image_proc)"/>
  <arg name="calibration_dir" doc="where NAME_transformer.yaml is written"/>
  <arg name="detector_config" doc="YAML of ArUco detector parameters for the tracker"/>
  <arg name="subpixel_corners" doc="true: the calibrator reads tracker/marker_corners (tycho_msgs/MarkerCorners)"/>
  <arg name="frames" doc="qualifying frames averaged"/>
  <arg name="max_residual_mm" doc="largest accepted fit residual, mm"/>
  <arg name="camera_pose" doc="true: find the camera's pose too (needs a calibrated camera_info)"/>
  <arg name="min_placements" doc="places, besides the first, where the board must lie still for the camera's pose"/>
  <arg name="min_cells" doc="cells of a 4 x 3 grid of the image those places must cover"/>

  <include file="$(find tycho_launchers)/launch/camera_source.launch" pass_all_args="true"/>
  <node pkg="tycho_tracker" type="tracker" name="tracker" output="screen" clear_params="true">
    <param name="crop" value="false"/>
    <!-- The whole image every frame: the board is laid down at a new place every second or two. -->
    <param name="search" value="full"/>
    <rosparam command="load" file="$(arg detector_config)"/>
  </node>
  <node pkg="tycho_transformer" type="calibrator" name="calibrator" output="screen" clear_params="true">
    <param name="subpixel_corners" value="$(arg subpixel_corners)"/>
    <param name="output_file" value="$(arg calibration_dir)/$(arg name)_transformer.yaml"/>
    <param name="frames" value="$(arg frames)"/>
    <param name="max_residual_mm" value="$(arg max_residual_mm)"/>
    <param name="camera_pose" value="$(arg camera_pose)"/>
    <param name="min_placements" value="$(arg min_placements)"/>
    <param name="min_cells" value="$(arg min_cells)"/>
  </node>
</launch>
