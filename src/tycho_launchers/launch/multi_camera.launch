<launch>
  <!-- Tycho: the whole tracking system.
         roslaunch tycho_launchers multi_camera.launch [camera:=vimba|sim] [crop:=false]
       Per camera namespace camera_<i>: camera, optional cropper, tracker, transformer; then the fusion
       of the arena description's cameras into /epuck_<j>/odometry/filtered and TF odom → base_link_<j>. -->
  <arg name="arena" default="$(find tycho_launchers)/config/arena.yaml" doc="the arena description: its cameras, each with its settings (docs/arena.md)"/>
  <arg name="cameras" default="" doc="comma-separated names of the arena description's cameras whose pipelines run here (e.g. camera_0); empty: all"/>
  <arg name="only_cameras" default="false" doc="true: only the pipelines of `cameras`, for a host of its own against the main host's master (no simulator, fusion, markers, recorder or RViz here; docs/hosts.md)"/>
  <arg name="camera" default="vimba" doc="vimba: the Allied Vision cameras of the arena description; sim: the simulated arena; video: video files or webcams (videos)"/>
  <arg name="crop" default="false" doc="true: track only each camera's region of interest (cropper_calibration.launch makes them)"/>
  <arg name="crop_dir"
       default="$(eval find('tycho_sim') + '/calibration' if camera == 'sim' else find('tycho_cropper') + '/config')"
       doc="where camera_I_cropper.yaml are: tycho_cropper/config for real cameras, tycho_sim/calibration for the simulated ones"/>
  <arg name="calibration_dir"
       default="$(eval find('tycho_sim') + '/calibration' if camera == 'sim' else find('tycho_transformer') + '/config')"
       doc="where camera_I_transformer.yaml are: tycho_transformer/config for real cameras, tycho_sim/calibration for the simulated ones"/>
  <arg name="detector_config" default="$(find tycho_launchers)/config/tracker_detector.yaml"
       doc="ArUco detector parameters of the trackers"/>
  <arg name="yaw_estimate" default="square_fit" doc="transformer yaw: top_edge (the original) | square_fit (half the noise)"/>
  <arg name="camera_model" default="true" doc="true: each transformer projects through its camera's pose (camera_pose in its calibration file); false: the original's similarity, exact only for cameras looking straight down"/>
  <arg name="id_confirmation" default="true" doc="true: each transformer publishes a tag once its ID is confirmed (new or jumping IDs seen in 2 of 3 frames, tag-sized, not inside another marker); false: every detection, as the original"/>
  <arg name="search" default="regions" doc="regions: each tracker searches around its tags' predicted positions and one eighth of the image per frame (a new tag is found within 16 frames, 1.1 s at 15 fps, 99 % of them within 8, 0.53 s; tycho_tracker.regions); full: the whole image every frame, as the original"/>
  <arg name="tracker_image" default="image_rect" doc="what the trackers read: image_rect (image_proc's rectified grey image: a third of the bytes) | image_rect_color"/>
  <arg name="subpixel_corners" default="true" doc="true: transformers read the trackers' sub-pixel corners (tracker/marker_corners); false: whole pixels (tracker/positions_stamped), as the original"/>
  <arg name="videos" default="" doc="video: comma-separated, one per camera of the arena description in its order: a video file (e.g. one video_dir recorded), or a webcam's device (/dev/video0) or number; empty: the description's videos; a camera left without one is not started"/>
  <arg name="video_fps" default="15" doc="video: frames published per second"/>
  <arg name="camera_info_dir" default="" doc="non-empty: the cameras' intrinsics are DIR/NAME_calibration.yaml (camera_calibration's; tycho_sim/config for a video of the simulated arena) instead of the arena description's"/>
  <arg name="video_dir" default="" doc="non-empty: every camera's debayered images also go to VIDEO_DIR/NAME.mkv (lossless; camera:=video videos:=… plays them back); vimba, or sim with camera_output raw"/>
  <arg name="fusion" default="robot_localization"
       doc="robot_localization: one ukf_localization_node per tag (the original); builtin: tycho_fusion, one node for all tags (where robot_localization is not packaged); none"/>
  <arg name="ukf_config" default="$(find tycho_launchers)/config/ukf_tycho_absolute.yaml"
       doc="robot_localization parameters of every tag's filter: ukf_tycho_absolute.yaml (all cameras absolute, rejection gates; see the file) or ukf_tycho.yaml (the original's)"/>
  <arg name="builtin_config" default="$(find tycho_launchers)/config/ukf_tycho_absolute.yaml"
       doc="the built-in fusion's robot_localization-style parameters: ukf_tycho_absolute.yaml (all cameras absolute) or ukf_tycho.yaml (the original's differential cameras 0 and 1)"/>
  <arg name="first_tag" default="0" doc="fused tag IDs: first_tag … last_tag"/>
  <arg name="last_tag" default="49" doc="fused tag IDs: first_tag … last_tag"/>
  <arg name="rviz" default="false" doc="true: RViz with config/rviz_cameras.rviz, its image display repeated for each camera of the arena (the cameras, the robots' frames and markers)"/>
  <arg name="record" default="false" doc="true: the experiment recorder (recorder.launch), started and stopped by ARGoS"/>
  <arg name="record_dir" default="$(env HOME)/rosbags" doc="record: directory of the bags"/>
  <arg name="record_video" default="true" doc="record: false leaves out the video bag (raw images of camera 2)"/>
  <arg name="min_free_gb" default="30" doc="record: GB that must stay free in record_dir"/>
  <!-- Simulated arena only. -->
  <arg name="scenario" default="robots" doc="sim: robots (e-pucks moving) | dictionary (all 50 tags on a sheet, for the ArUco analysis) | static"/>
  <arg name="robot_count" default="20" doc="sim: number of e-pucks"/>
  <arg name="seed" default="0" doc="sim: random seed"/>
  <arg name="realism" default="default" doc="sim: image effects, default | clean"/>
  <arg name="camera_output" default="raw" doc="sim: raw (Bayer images with lens distortion, through image_proc, as the real cameras) | rectified (drawn rectified, no image_proc; cheaper)"/>
  <arg name="arena_origin" default="" doc="sim: pose of the calibration board (keep the value used at calibration); empty: the simulator's default, 3 cm off centre, turned 2.9°"/>
  <arg name="real_time_factor" default="1.0" doc="sim: below 1 runs slower than real time"/>
  <arg name="use_sim_time" default="false" doc="sim: stamp with simulated time and publish /clock"/>
  <arg name="sim_camera_info_dir" default="" doc="sim: where the simulated cameras keep calibrations that camera_calibration commits (camera_I_calibration.yaml); empty: each publishes its lens as it is"/>
  <arg name="camera_outages" default="[]" doc="sim: cameras switched off, [[index, start s, end s], ...]"/>
  <arg name="camera_bumps" default="[]" doc="sim: cameras moved, [[index, start s, dx, dy, dz, dyaw, dtilt_x, dtilt_y, ramp s], ...] (m, rad; ramp 0: at once)"/>
  <arg name="wrong_id_rate" default="0.0" doc="sim: probability per camera and frame of a tag seen as another ID"/>
  <arg name="far_jump_rate" default="0.0" doc="sim: probability per camera and frame of a tag seen again elsewhere"/>

  <!-- A video is played on the wall clock (image_publisher stamps each frame as it sends it). -->
  <param if="$(eval camera == 'video')" name="/use_sim_time" value="false"/>

  <!-- The main host's part: everything but the camera pipelines. -->
  <group unless="$(arg only_cameras)">
    <include if="$(eval camera == 'sim')" file="$(find tycho_launchers)/launch/sim_arena.launch">
      <arg name="scenario" value="$(arg scenario)"/>
      <arg name="robot_count" value="$(arg robot_count)"/>
      <arg name="seed" value="$(arg seed)"/>
      <arg name="realism" value="$(arg realism)"/>
      <arg name="camera_output" value="$(arg camera_output)"/>
      <arg name="arena_origin" value="$(arg arena_origin)"/>
      <arg name="real_time_factor" value="$(arg real_time_factor)"/>
      <arg name="use_sim_time" value="$(arg use_sim_time)"/>
      <arg name="camera_outages" value="$(arg camera_outages)"/>
      <arg name="camera_bumps" value="$(arg camera_bumps)"/>
      <arg name="camera_info_dir" value="$(arg sim_camera_info_dir)"/>
      <arg name="arena" value="$(arg arena)"/>
      <arg name="wrong_id_rate" value="$(arg wrong_id_rate)"/>
      <arg name="far_jump_rate" value="$(arg far_jump_rate)"/>
    </include>

    <!-- robot_localization's filters, one per tag, each with one input per camera of the arena description,
         are started by the cameras node below. -->
    <node if="$(eval fusion == 'builtin')" pkg="tycho_fusion" type="fusion" name="fusion" output="screen"
          clear_params="true">
      <rosparam command="load" file="$(arg builtin_config)"/>
      <param name="arena" value="$(arg arena)"/>
      <rosparam param="tags" subst_value="true">$(eval list(range(int(first_tag), int(last_tag) + 1)))</rosparam>
    </node>

    <!-- Markers of the robots and the cameras' views for RViz: it costs nothing until someone subscribes. -->
    <node pkg="tycho_monitor" type="markers" name="markers" output="screen" clear_params="true">
      <param name="arena" value="$(arg arena)"/>
    </node>

    <!-- Whether the cameras still agree with each other (a bumped camera is WARN within seconds). -->
    <node pkg="tycho_monitor" type="consistency" name="consistency" output="screen" clear_params="true">
      <param name="arena" value="$(arg arena)"/>
    </node>

    <include if="$(arg record)" file="$(find tycho_launchers)/launch/recorder.launch">
      <arg name="output_dir" value="$(arg record_dir)"/>
      <arg name="video" value="$(arg record_video)"/>
      <arg name="min_free_gb" value="$(arg min_free_gb)"/>
      <arg name="arena" value="$(arg arena)"/>
    </include>
  </group>

  <!-- Every camera of the arena description: its source and camera_pipeline.launch, in its namespace. -->
  <node pkg="tycho_launchers" type="cameras" name="$(eval 'cameras_' + cameras.replace(',', '_') if only_cameras else 'cameras')"
        output="screen" required="true" clear_params="true">
    <param name="arena" value="$(arg arena)"/>
    <param name="pipeline" value="camera_pipeline.launch"/>
    <rosparam param="only" subst_value="true">$(eval cameras.split(','))</rosparam>
    <param if="$(eval fusion == 'robot_localization' and not only_cameras)" name="robot_localization/config" value="$(arg ukf_config)"/>
    <param if="$(eval fusion == 'robot_localization' and not only_cameras)" name="robot_localization/first_tag" value="$(arg first_tag)"/>
    <param if="$(eval fusion == 'robot_localization' and not only_cameras)" name="robot_localization/last_tag" value="$(arg last_tag)"/>
    <param name="args/camera" value="$(arg camera)"/>
    <param name="args/camera_output" value="$(arg camera_output)"/>
    <param name="args/crop" value="$(arg crop)"/>
    <param name="args/crop_dir" value="$(arg crop_dir)" type="str"/>
    <param name="args/calibration_dir" value="$(arg calibration_dir)" type="str"/>
    <param name="args/detector_config" value="$(arg detector_config)" type="str"/>
    <param name="args/subpixel_corners" value="$(arg subpixel_corners)"/>
    <param name="args/tracker_image" value="$(arg tracker_image)"/>
    <param name="args/search" value="$(arg search)"/>
    <param name="args/yaw_estimate" value="$(arg yaw_estimate)"/>
    <param name="args/camera_model" value="$(arg camera_model)"/>
    <param name="args/id_confirmation" value="$(arg id_confirmation)"/>
    <param name="args/videos" value="$(arg videos)" type="str"/>
    <param name="args/video_fps" value="$(arg video_fps)"/>
    <param name="args/camera_info_dir" value="$(arg camera_info_dir)" type="str"/>
    <param name="args/video_dir" value="$(arg video_dir)" type="str"/>
    <param name="args/compress" value="$(arg record)"/>
    <param name="rviz" value="$(eval rviz and not only_cameras)"/>
  </node>
</launch>
