<launch>
  <!-- Cropper calibration: a window per camera shows its live image; click the region of interest.
         roslaunch tycho_launchers cropper_calibration.launch [camera:=vimba|sim] [ratio:=0.8]
       Left click adds a vertex, Backspace (Ctrl-Z) removes the last, right click or Enter closes the
       polygon (3 vertices at least) and writes crop_dir/camera_<i>_cropper.yaml, Esc cancels that camera
       (its file untouched). The launch ends by itself once every window is done. -->
  <arg name="arena" default="$(find tycho_launchers)/config/arena.yaml" doc="the arena description: its cameras, each with its settings (docs/arena.md)"/>
  <arg name="camera" default="vimba" doc="vimba: the Allied Vision cameras of the arena description; sim: the simulated arena"/>
  <arg name="ratio" default="0.8" doc="display scale of the images (0.8: 1620 × 1220 shown as 1296 × 976)"/>
  <arg name="crop_dir"
       default="$(eval find('tycho_sim') + '/calibration' if camera == 'sim' else find('tycho_cropper') + '/config')"
       doc="where camera_I_cropper.yaml are written: tycho_cropper/config for real cameras, tycho_sim/calibration for the simulated ones"/>
  <arg name="timeout" default="0" doc="s before the supervisor gives up (0: never; a person is clicking)"/>
  <!-- Simulated arena only. -->
  <arg name="robot_count" default="20" doc="sim: number of e-pucks"/>
  <arg name="realism" default="default" doc="sim: image effects, default | clean"/>
  <arg name="arena_origin" default="" doc="sim: pose of the calibration board (keep the value used at calibration)"/>
  <arg name="real_time_factor" default="1.0" doc="sim: below 1 runs slower than real time"/>
  <arg name="camera_output" default="raw" doc="sim: raw (Bayer images through image_proc, as the real cameras) | rectified (drawn rectified, no image_proc)"/>

  <node pkg="tycho_cropper" type="supervisor" name="supervisor" output="screen" required="true">
    <param name="timeout" value="$(arg timeout)"/>
    <param name="arena" value="$(arg arena)"/>
  </node>
  <include if="$(eval camera == 'sim')" file="$(find tycho_launchers)/launch/sim_arena.launch">
    <arg name="arena" value="$(arg arena)"/>
    <arg name="scenario" value="robots"/>
    <arg name="robot_count" value="$(arg robot_count)"/>
    <arg name="realism" value="$(arg realism)"/>
    <arg name="arena_origin" value="$(arg arena_origin)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="camera_output" value="$(arg camera_output)"/>
  </include>
  <!-- Every camera of the arena description: its source and camera_cropper_calibration.launch, in its namespace. -->
  <node pkg="tycho_launchers" type="cameras" name="cameras" output="screen" required="true" clear_params="true">
    <param name="arena" value="$(arg arena)"/>
    <param name="pipeline" value="camera_cropper_calibration.launch"/>
    <param name="args/camera" value="$(arg camera)"/>
    <param name="args/camera_output" value="$(arg camera_output)"/>
    <param name="args/ratio" value="$(arg ratio)"/>
    <param name="args/crop_dir" value="$(arg crop_dir)" type="str"/>
  </node>
</launch>
