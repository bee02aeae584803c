<launch>
  <!-- Test fixture: camera 0's transformer calibrator alone, fed by the test itself. -->
  <arg name="output_file"/>
  <arg name="frames" default="5"/>
  <node ns="camera_0" pkg="tycho_transformer" type="calibrator" name="calibrator" output="screen">
    <param name="output_file" value="$(arg output_file)"/>
    <param name="frames" value="$(arg frames)"/>
    <param name="subpixel_corners" value="false"/>
  </node>
</launch>
