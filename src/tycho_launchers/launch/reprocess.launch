<launch>
  <!-- Tycho: a recorded experiment re-processed: the transformers and the fusion run again on a summary
       bag's tracker output, with the calibration in force when it was recorded or with corrected files,
       into a new summary bag beside it (tycho_recorder's reprocess; docs/reprocess.md). Needs no camera,
       no clock and no other node; roslaunch ends when the bag is written.
         roslaunch tycho_launchers reprocess.launch bag:=BAG [calibration_dir:=DIR] [video_bag:=VIDEO] [output:=PATH]
             [fusion:=builtin|robot_localization] [replay:=true] [rate:=R] -->
  <arg name="bag" doc="the summary bag to re-process"/>
  <arg name="calibration_dir" default="" doc="directory of corrected NAME_transformer.yaml; empty: the calibration recorded in the bag (the one in force)"/>
  <arg name="fusion" default="builtin" doc="builtin: tycho_fusion, as fast as it computes; robot_localization: its filters, fed by a play of the cameras' poses at `rate` on a private master (where it is installed)"/>
  <arg name="replay" default="false" doc="builtin: true runs the fusion node itself, fed by a play at `rate`, as for robot_localization"/>
  <arg name="rate" default="1.0" doc="fusion robot_localization, or replay: the play's rate (× real time)"/>
  <arg name="video_bag" default="" doc="the experiment's video bag: the cameras whose images it holds (camera_2's) are tracked again from them instead of their recorded frames"/>
  <arg name="detector_config" default="$(find tycho_launchers)/config/tracker_detector.yaml" doc="video_bag: the trackers' ArUco detector parameters"/>
  <arg name="search" default="regions" doc="video_bag: the trackers' search, regions | full"/>
  <arg name="output" default="" doc="the new bag; empty: STEM-reprocessed.bag beside the bag (never over a file)"/>
  <arg name="arena" default="$(find tycho_launchers)/config/arena.yaml" doc="the arena description the experiment ran with"/>
  <!-- As in multi_camera.launch: keep the values the experiment ran with. -->
  <arg name="yaw_estimate" default="square_fit" doc="transformer yaw: top_edge | square_fit"/>
  <arg name="camera_model" default="true" doc="true: the transformers project through the camera's pose where the calibration has it; false: the similarity"/>
  <arg name="id_confirmation" default="true" doc="true: a tag is published once its ID is confirmed; false: every detection"/>
  <arg name="builtin_config" default="$(find tycho_launchers)/config/ukf_tycho_absolute.yaml" doc="the built-in fusion's robot_localization-style parameters"/>
  <arg name="ukf_config" default="$(find tycho_launchers)/config/ukf_tycho_absolute.yaml" doc="fusion robot_localization: its filters' parameters"/>
  <arg name="first_tag" default="0" doc="fused tag IDs: first_tag … last_tag"/>
  <arg name="last_tag" default="49" doc="fused tag IDs: first_tag … last_tag"/>

  <node pkg="tycho_recorder" type="reprocess" name="reprocess" output="screen" required="true" clear_params="true">
    <param name="bag" value="$(arg bag)"/>
    <param name="calibration_dir" value="$(arg calibration_dir)" type="str"/>
    <param name="fusion" value="$(arg fusion)"/>
    <param name="replay" value="$(arg replay)"/>
    <param name="rate" value="$(arg rate)" type="double"/>
    <param name="output" value="$(arg output)" type="str"/>
    <param name="video_bag" value="$(arg video_bag)" type="str"/>
    <rosparam if="$(eval video_bag != '')" command="load" ns="tracker" file="$(arg detector_config)"/>
    <param name="tracker/search" value="$(arg search)"/>
    <param name="arena" value="$(arg arena)"/>
    <param name="transformer/yaw_estimate" value="$(arg yaw_estimate)"/>
    <param name="transformer/use_camera_pose" value="$(arg camera_model)"/>
    <param unless="$(arg id_confirmation)" name="transformer/confirm_count" value="1"/>
    <param unless="$(arg id_confirmation)" name="transformer/size_tolerance" value="1000.0"/>
    <rosparam command="load" ns="builtin" file="$(arg builtin_config)"/>
    <rosparam if="$(eval fusion == 'robot_localization')" command="load" ns="robot_localization" file="$(arg ukf_config)"/>
    <rosparam param="builtin/tags" subst_value="true">$(eval list(range(int(first_tag), int(last_tag) + 1)))</rosparam>
  </node>
</launch>
