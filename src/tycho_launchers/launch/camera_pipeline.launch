<launch>
  <!-- One camera's pipeline, started by the cameras node (multi_camera.launch) inside the camera's
       namespace for each camera of the arena description: [camera source] → [cropper] → tracker →
       transformer. -->
  <arg name="index" doc="the camera's place in the arena description (0, 1, ...)"/>
  <arg name="name" doc="the camera's name in the arena description: its namespace, frame and file names"/>
  <arg name="camera" doc="vimba (the real camera driver, started beside this) | sim (the simulated arena, started once elsewhere) | video (image_publisher; camera_source.launch)"/>
  <arg name="video" doc="video: this camera's video file or webcam"/>
  <arg name="video_fps" doc="video: frames published per second"/>
  <arg name="video_dir" doc="non-empty: this camera's debayered images also go to VIDEO_DIR/NAME.mkv"/>
  <arg name="intrinsics" doc="camera_calibration's file of this camera (video: the video's camera)"/>
  <arg name="camera_output" default="raw" doc="sim: raw (Bayer images through image_proc) | rectified (no image_proc)"/>
  <arg name="crop" doc="true: only the region of interest of crop_dir/NAME_cropper.yaml is tracked"/>
  <arg name="crop_dir" doc="directory of NAME_cropper.yaml"/>
  <arg name="calibration_dir" doc="directory of NAME_transformer.yaml"/>
  <arg name="detector_config" doc="YAML of ArUco detector parameters for the tracker"/>
  <arg name="subpixel_corners" doc="true: the transformer reads tracker/marker_corners (tycho_msgs/MarkerCorners)"/>
  <arg name="tracker_image" default="image_rect" doc="what the tracker reads: image_rect (image_proc's grey image) | image_rect_color"/>
  <arg name="search" default="regions" doc="the tracker's search: regions | full"/>
  <arg name="yaw_estimate" doc="transformer yaw: top_edge (the original) | square_fit"/>
  <arg name="camera_model" doc="true: the transformer projects through the camera's pose where the calibration has it; false: the original's similarity"/>
  <arg name="compress" doc="true (recording): a compressor makes camera/image_rect_color/compressed for the summary bag"/>
  <arg name="compress_rate" default="2" doc="compressed images per second"/>
  <arg name="id_confirmation" doc="true: the transformer publishes a tag once its ID is confirmed; false: every detection, as the original"/>

  <include file="$(find tycho_launchers)/launch/camera_source.launch" pass_all_args="true"/>
  <!-- The tracker masks its images itself with the cropper's file (no second copy of every image);
       the cropper still serves image_cropped to any other consumer, on demand. -->
  <node if="$(arg crop)" pkg="tycho_cropper" type="cropper" name="cropper" output="screen" clear_params="true">
    <param name="polygon_file" value="$(arg crop_dir)/$(arg name)_cropper.yaml"/>
  </node>
  <node pkg="tycho_tracker" type="tracker" name="tracker" output="screen" clear_params="true">
    <remap from="camera/image_rect" to="camera/$(arg tracker_image)"/>
    <param name="crop" value="$(arg crop)"/>
    <param name="search" value="$(arg search)"/>
    <param if="$(arg crop)" name="crop_file" value="$(arg crop_dir)/$(arg name)_cropper.yaml"/>
    <rosparam command="load" file="$(arg detector_config)"/>
  </node>
  <node pkg="tycho_transformer" type="transformer" name="transformer" output="screen" clear_params="true">
    <param name="subpixel_corners" value="$(arg subpixel_corners)"/>
    <param name="calibration_file" value="$(arg calibration_dir)/$(arg name)_transformer.yaml"/>
    <param name="yaw_estimate" value="$(arg yaw_estimate)"/>
    <param name="use_camera_pose" value="$(arg camera_model)"/>
    <param unless="$(arg id_confirmation)" name="confirm_count" value="1"/>
    <param unless="$(arg id_confirmation)" name="size_tolerance" value="1000.0"/>
  </node>
  <node if="$(arg compress)" pkg="tycho_recorder" type="compressor" name="compressor" output="screen" clear_params="true">
    <param name="rate" value="$(arg compress_rate)"/>
  </node>
</launch>
