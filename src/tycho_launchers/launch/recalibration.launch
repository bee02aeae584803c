<launch>
  <!-- Recalibration of one camera from the robots, without the board, while the experiment runs
       (multi_camera.launch up, robots moving through the camera's overlaps with the others):
         roslaunch tycho_launchers recalibration.launch camera:=camera_1
       After `duration` s the camera's pose is fitted to the tags the other cameras place, checked, and
       written into its calibration file (the previous one kept as a .bak beside it); its transformer
       picks the file up by itself. The launch ends when the recalibrator does. -->
  <arg name="camera" doc="the camera to recalibrate: its name in the arena description (e.g. camera_1)"/>
  <arg name="arena" default="$(find tycho_launchers)/config/arena.yaml" doc="the arena description: the other cameras are its other cameras (docs/arena.md)"/>
  <arg name="calibration_dir" default="$(find tycho_transformer)/config" doc="where CAMERA_transformer.yaml is: the file the camera's transformer reads (multi_camera.launch's calibration_dir; on the simulated arena tycho_sim/calibration)"/>
  <arg name="duration" default="60" doc="s of moving robots to collect"/>
  <arg name="min_tags" default="8" doc="different tags needed among the pairs of a marker and another camera's pose"/>
  <arg name="min_cells" default="8" doc="cells of a 4 x 3 grid of the image the pairs must cover"/>
  <arg name="keep_height" default="true" doc="true: the camera's height stays what its calibration says (the other cameras' scale errors would become it); false: fitted too, for a mount that sagged"/>

  <node ns="$(arg camera)" pkg="tycho_transformer" type="recalibrator" name="recalibrator" output="screen"
        required="true" clear_params="true">
    <param name="arena" value="$(arg arena)"/>
    <param name="calibration_file" value="$(arg calibration_dir)/$(arg camera)_transformer.yaml"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="min_tags" value="$(arg min_tags)"/>
    <param name="min_cells" value="$(arg min_cells)"/>
    <param name="keep_height" value="$(arg keep_height)"/>
  </node>
</launch>
