<launch>
  <!-- The simulated arena in place of the arena description's real cameras: as their drivers do, raw Bayer images
       through each camera's lens on /camera_<i>/camera/image_raw and camera_info on
       /camera_<i>/camera/camera_info (camera_source.launch runs image_proc on them), or with
       camera_output rectified, image_proc's /camera_<i>/camera/image_rect_color drawn directly;
       ground truth on /sim/epuck_<j>/ground_truth. -->
  <arg name="arena" default="$(find tycho_launchers)/config/arena.yaml" doc="the arena description: the simulated cameras are its cameras' sim blocks"/>
  <arg name="scenario" default="robots" doc="robots | static | calibration_board | dictionary | checkerboard (camera_calibration's board carried through the views)"/>
  <arg name="checkerboard_camera" default="" doc="scenario checkerboard: the camera whose view the board tours (camera_0 …); empty: each in turn"/>
  <arg name="robot_count" default="20" doc="number of e-pucks (robots, static)"/>
  <arg name="robot_ids" default="[]" doc="tag IDs of the e-pucks, e.g. [3, 5, 8]; [] means 0 … robot_count − 1"/>
  <arg name="seed" default="0" doc="seed of placement, motion and noise"/>
  <arg name="rate" default="15" doc="frames per second (simulated time)"/>
  <arg name="realism" default="default" doc="image effects: default | clean"/>
  <arg name="camera_output" default="raw" doc="raw: Bayer images with lens distortion on camera/image_raw, as the real cameras | rectified: bgr8 on camera/image_rect_color, drawn as image_proc would make it (cheaper)"/>
  <arg name="real_time_factor" default="1.0" doc="below 1 runs slower than real time (use with use_sim_time)"/>
  <arg name="use_sim_time" default="false" doc="publish /clock and stamp with simulated time"/>
  <arg name="arena_origin" default="" doc="pose [x, y, yaw] of the calibration board (the arena frame) in the world; empty: the simulator's default, 3 cm off centre, turned 2.9°"/>
  <arg name="camera_info_dir" default="" doc="where the simulated cameras keep their calibrations (camera_I_calibration.yaml, as camera_calibration's COMMIT stores them through camera/set_camera_info); empty: each camera publishes its lens as it is"/>
  <arg name="camera_outages" default="[]" doc="cameras switched off: [[index, start s, end s], ...] (simulated time)"/>
  <arg name="camera_bumps" default="[]" doc="cameras moved: [[index, start s, dx, dy, dz, dyaw, dtilt_x, dtilt_y, ramp s], ...] (simulated time; m, rad; ramp 0: at once, else a steady drift)"/>
  <arg name="wrong_id_rate" default="0.0" doc="probability per camera and frame of a robot's tag seen as another ID (misreads on purpose)"/>
  <arg name="far_jump_rate" default="0.0" doc="probability per camera and frame of a robot's tag seen again elsewhere (misreads on purpose)"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <node pkg="tycho_sim" type="arena" name="sim_arena" output="screen" required="true">
    <param name="arena" value="$(arg arena)"/>
    <param name="scenario" value="$(arg scenario)"/>
    <param name="robot_count" value="$(arg robot_count)"/>
    <rosparam param="robot_ids" subst_value="true">$(arg robot_ids)</rosparam>
    <param name="seed" value="$(arg seed)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="realism" value="$(arg realism)"/>
    <param name="camera_output" value="$(arg camera_output)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <rosparam if="$(eval arena_origin != '')" param="arena_origin" subst_value="true">$(arg arena_origin)</rosparam>
    <rosparam param="camera_outages" subst_value="true">$(arg camera_outages)</rosparam>
    <rosparam param="camera_bumps" subst_value="true">$(arg camera_bumps)</rosparam>
    <param name="wrong_id_rate" value="$(arg wrong_id_rate)"/>
    <param name="far_jump_rate" value="$(arg far_jump_rate)"/>
    <param name="camera_info_dir" value="$(arg camera_info_dir)"/>
    <param name="checkerboard_camera" value="$(arg checkerboard_camera)"/>
  </node>
</launch>
