<launch>
  <!-- Transformer calibration: lay the nine-tag board still at the centre of the arena, aligned with
       its axes, and run
         roslaunch tycho_launchers transformer_calibration.launch [camera:=vimba|sim]
       then lay it down still, for a second or so each, at other places all over every camera's view.
       The first spell fixes the arena frame, the other places each camera's pose; each calibrator
       says which parts of its image still lack a placement and writes camera_<i>_transformer.yaml
       into calibration_dir. The launch ends by itself once all three are done (or after the
       supervisor's timeout). -->
  <arg name="arena" default="$(find tycho_launchers)/config/arena.yaml" doc="the arena description: its cameras, each with its settings (docs/arena.md)"/>
  <arg name="camera" default="vimba" doc="vimba: the Allied Vision cameras of the arena description; sim: the simulated arena's board"/>
  <arg name="calibration_dir"
       default="$(eval find('tycho_sim') + '/calibration' if camera == 'sim' else find('tycho_transformer') + '/config')"
       doc="where camera_I_transformer.yaml are written: tycho_transformer/config for real cameras, tycho_sim/calibration for the simulated ones"/>
  <arg name="detector_config" default="$(find tycho_launchers)/config/tracker_detector.yaml"
       doc="ArUco detector parameters of the trackers"/>
  <arg name="subpixel_corners" default="true" doc="true: transformers read the trackers' sub-pixel corners (tracker/marker_corners); false: whole pixels (tracker/positions_stamped), as the original"/>
  <arg name="frames" default="30" doc="qualifying frames averaged per camera"/>
  <arg name="max_residual_mm" default="5.0" doc="refuse a calibration whose fit residual (RMS) exceeds this"/>
  <arg name="camera_pose" default="true" doc="true: find each camera's pose (the camera model; needs calibrated camera_info); false: the original's similarity only, from the board alone"/>
  <arg name="min_placements" default="8" doc="places, besides the first, where the board must lie still in each camera's view for its pose"/>
  <arg name="min_cells" default="8" doc="cells of a 4 x 3 grid of each image those places must cover"/>
  <arg name="timeout" default="600" doc="s before the supervisor gives up"/>
  <!-- Simulated arena only. -->
  <arg name="realism" default="default" doc="sim: image effects, default | clean"/>
  <arg name="camera_output" default="raw" doc="sim: raw (Bayer images with lens distortion, through image_proc, as the real cameras) | rectified (drawn rectified, no image_proc; cheaper)"/>
  <arg name="arena_origin" default="" doc="sim: pose [x, y, yaw] of the board in the world; empty: the simulator's default, 3 cm off centre, turned 2.9°"/>
  <arg name="real_time_factor" default="1.0" doc="sim: below 1 runs slower than real time"/>
  <arg name="robot_count" default="20" doc="sim: e-pucks driving around the board (those whose tags are on the board stay out)"/>
  <arg name="seed" default="0" doc="sim: random seed of the robots' walk"/>

  <node pkg="tycho_transformer" type="supervisor" name="supervisor" output="screen" required="true">
    <param name="timeout" value="$(arg timeout)"/>
    <param name="arena" value="$(arg arena)"/>
  </node>
  <include if="$(eval camera == 'sim')" file="$(find tycho_launchers)/launch/sim_arena.launch">
    <arg name="arena" value="$(arg arena)"/>
    <arg name="scenario" value="calibration_board"/>
    <arg name="realism" value="$(arg realism)"/>
    <arg name="camera_output" value="$(arg camera_output)"/>
    <arg name="arena_origin" value="$(arg arena_origin)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="robot_count" value="$(arg robot_count)"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>
  <!-- Every camera of the arena description: its source and camera_calibration_pipeline.launch, in its namespace. -->
  <node pkg="tycho_launchers" type="cameras" name="cameras" output="screen" required="true" clear_params="true">
    <param name="arena" value="$(arg arena)"/>
    <param name="pipeline" value="camera_calibration_pipeline.launch"/>
    <param name="args/camera" value="$(arg camera)"/>
    <param name="args/camera_output" value="$(arg camera_output)"/>
    <param name="args/calibration_dir" value="$(arg calibration_dir)" type="str"/>
    <param name="args/detector_config" value="$(arg detector_config)" type="str"/>
    <param name="args/subpixel_corners" value="$(arg subpixel_corners)"/>
    <param name="args/frames" value="$(arg frames)"/>
    <param name="args/max_residual_mm" value="$(arg max_residual_mm)"/>
    <param name="args/camera_pose" value="$(arg camera_pose)"/>
    <param name="args/min_placements" value="$(arg min_placements)"/>
    <param name="args/min_cells" value="$(arg min_cells)"/>
  </node>
</launch>
