<launch>
  <!-- The experiment recorder: two bags per experiment (summary and video), started and stopped by
       ARGoS on /argos3/status, or by the services /recorder/start and /recorder/stop (std_srvs/Trigger);
       its state on /recorder/state.
         roslaunch tycho_launchers recorder.launch [output_dir:=DIR] [video:=false]
       multi_camera.launch record:=true includes it, and then runs in each camera's pipeline a
       compressor: the JPEG copies of its images for the summary bag, where no image_transport plugin
       makes them. -->
  <arg name="arena" default="$(find tycho_launchers)/config/arena.yaml" doc="the arena description: its record_video cameras' images go to the video bag"/>
  <arg name="output_dir" default="$(env HOME)/rosbags" doc="directory of the bags"/>
  <arg name="video" default="true" doc="false: the summary bag only (no raw images of the record_video cameras, about 6 GB a minute each)"/>
  <arg name="summary_topics" default="" doc="YAML list of regular expressions of the summary bag's topics; empty: the recorder's default (the original's, with each camera's positions and odometry)"/>
  <arg name="video_topics" default="" doc="YAML list of regular expressions of the video bag's topics; empty: the recorder's default"/>
  <arg name="min_free_gb" default="30" doc="GB that must stay free in output_dir, or recording is refused or stopped"/>

  <node pkg="tycho_recorder" type="recorder_node" name="recorder" output="screen" clear_params="true" respawn="true" respawn_delay="1">
    <param name="output_dir" value="$(arg output_dir)"/>
    <param name="min_free_gb" value="$(arg min_free_gb)"/>
    <param name="arena" value="$(arg arena)"/>
    <rosparam if="$(eval summary_topics != '')" param="summary_topics" subst_value="true">$(arg summary_topics)</rosparam>
    <rosparam if="$(eval video_topics != '')" param="video_topics" subst_value="true">$(arg video_topics)</rosparam>
    <rosparam unless="$(arg video)" param="video_topics">[]</rosparam>
  </node>
</launch>
