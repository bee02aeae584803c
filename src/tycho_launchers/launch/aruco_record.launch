<launch>
  <!-- One bag for the ArUco analysis (report §7): with the tracking system running
       (multi_camera.launch), hold the printed DICT_4X4_50 sheet at tag height (14 cm) and move it over
       the cameras' overlap at a realistic speed while
         roslaunch tycho_launchers aruco_record.launch [duration:=60] [output_dir:=~/rosbags]
       records each camera's positions_stamped, epuck_<j>/odom and view (the report's
       rosbag record of 60 s, through the Tycho recorder: the bag says when every topic was
       subscribed, and the analysis counts from there). The launch ends by itself after `duration`
       seconds of confirmed recording. Repeat (ten times in the report), then
         rosrun tycho_aruco aruco_analysis.py ~/rosbags -->
  <arg name="duration" default="60" doc="seconds of recording, from the moment every topic is subscribed"/>
  <arg name="output_dir" default="$(env HOME)/rosbags" doc="directory of the bags (made if missing)"/>
  <arg name="prefix" default="aruco" doc="bag names: PREFIX-YYYYmmdd-HHMMSS-summary.bag"/>
  <arg name="min_free_gb" default="1" doc="GB that must stay free in output_dir (a 60 s bag is about 10 MB)"/>
  <arg name="start_timeout" default="60" doc="s for rosbag to subscribe to the ~150 topics (over 15 s on a busy 2-core machine)"/>
  <node pkg="tycho_recorder" type="recorder_node" name="aruco_recorder" output="screen" required="true"
        clear_params="true">
    <param name="duration" value="$(arg duration)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
    <param name="bag_prefix" value="$(arg prefix)"/>
    <param name="min_free_gb" value="$(arg min_free_gb)"/>
    <param name="start_timeout" value="$(arg start_timeout)"/>
    <rosparam param="summary_topics">['/([^/]+)/tracker/positions_stamped', '/([^/]+)/epuck_([0-9]+)/odom', '/([^/]+)/view', '/aruco_recorder/state']</rosparam>
    <rosparam param="video_topics">[]</rosparam>
  </node>
</launch>
