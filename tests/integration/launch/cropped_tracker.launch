<launch>
  <!-- Test fixture: camera 0's cropper and tracker reading crop_dir/camera_0_cropper.yaml, fed by the test. -->
  <arg name="crop_dir"/>
  <group ns="camera_0">
    <node pkg="tycho_cropper" type="cropper" name="cropper" output="screen" clear_params="true">
      <param name="polygon_file" value="$(arg crop_dir)/camera_0_cropper.yaml"/>
    </node>
    <node pkg="tycho_tracker" type="tracker" name="tracker" output="screen" clear_params="true">
      <param name="crop" value="true"/>
      <param name="crop_file" value="$(arg crop_dir)/camera_0_cropper.yaml"/>
      <param name="search" value="full"/>
    </node>
  </group>
</launch>
