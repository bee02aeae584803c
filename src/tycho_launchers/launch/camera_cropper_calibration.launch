<launch>
  <!-- One camera during the cropper calibration, included by cropper_calibration.launch inside
       namespace camera_<index>: [real camera driver] → the calibrator's window. -->
  <arg name="index" doc="camera index: 0, 1 or 2"/>
  <arg name="camera" doc="vimba | sim"/>
  <arg name="ratio" doc="display scale of the image"/>
  <arg name="crop_dir" doc="where camera_INDEX_cropper.yaml is written"/>

  <include if="$(eval camera == 'vimba')" file="$(find tycho_launchers)/launch/mono_camera_$(arg index).launch"/>
  <node pkg="tycho_cropper" type="calibrator" name="calibrator" output="screen" clear_params="true">
    <param name="ratio" value="$(arg ratio)"/>
    <param name="index" value="$(arg index)"/>
    <param name="output_file" value="$(arg crop_dir)/camera_$(arg index)_cropper.yaml"/>
  </node>
</launch>
