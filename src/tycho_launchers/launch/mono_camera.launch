<launch>
  <!-- One Allied Vision GigE camera through avt_vimba_camera (template of its release 1.1.0), with
       image_proc (image_proc.launch) debayering and rectifying into camera/image_rect(_color). Started inside
       each camera's namespace by the cameras node (multi_camera.launch and the calibrations) with the
       camera's vimba settings from the arena description (ip, guid, ...), frame_id its name and
       camera_info_url its intrinsics. -->
  <arg name="name" default="camera"/>
  <arg name="ip" doc="camera IP address (Vimba Viewer shows it)"/>
  <arg name="guid" doc="camera GUID (Vimba Viewer shows it)"/>
  <arg name="frame_id"/>
  <arg name="camera_info_url" doc="camera_calibration YAML of this camera"/>
  <arg name="image_proc" default="true"/>
  <arg name="use_measurement_time" default="false"/>
  <arg name="ptp_offset" default="-37"/>
  <arg name="print_all_features" default="false"/>
  <arg name="acquisition_mode" default="Continuous"/>
  <arg name="acquisition_rate" default="15"/>
  <arg name="trigger_source" default="FixedRate"/>
  <arg name="trigger_mode" default="On"/>
  <arg name="trigger_selector" default="FrameStart"/>
  <arg name="trigger_activation" default="RisingEdge"/>
  <arg name="trigger_delay" default="0.0"/>
  <arg name="exposure" default="32000" doc="µs; adjust to the arena's light (report §2.2)"/>
  <arg name="exposure_auto" default="Off"/>
  <arg name="exposure_auto_alg" default="FitRange"/>
  <arg name="exposure_auto_tol" default="5"/>
  <arg name="exposure_auto_max" default="50000"/>
  <arg name="exposure_auto_min" default="50000"/>
  <arg name="exposure_auto_outliers" default="50000"/>
  <arg name="exposure_auto_rate" default="50000"/>
  <arg name="exposure_auto_target" default="50000"/>
  <arg name="gain" default="0"/>
  <arg name="gain_auto" default="Off"/>
  <arg name="gain_auto_adjust_tol" default="5"/>
  <arg name="gain_auto_max" default="32"/>
  <arg name="gain_auto_min" default="0"/>
  <arg name="gain_auto_outliers" default="0"/>
  <arg name="gain_auto_rate" default="50"/>
  <arg name="gain_auto_target" default="50"/>
  <arg name="balance_ratio_abs" default="1.25"/>
  <arg name="balance_ratio_selector" default="Red"/>
  <arg name="whitebalance_auto" default="Continuous"/>
  <arg name="whitebalance_auto_tol" default="5"/>
  <arg name="whitebalance_auto_rate" default="100"/>
  <arg name="binning_x" default="1"/>
  <arg name="binning_y" default="1"/>
  <arg name="decimation_x" default="1"/>
  <arg name="decimation_y" default="1"/>
  <arg name="width" default="1620"/>
  <arg name="height" default="1220"/>
  <arg name="offset_x" default="0"/>
  <arg name="offset_y" default="0"/>
  <arg name="pixel_format" default="BayerRG8"/>
  <arg name="stream_bytes_per_second" default="35000000"/>
  <arg name="ptp_mode" default="Off"/>
  <arg name="sync_in_selector" default="SyncIn1"/>
  <arg name="sync_out_polarity" default="Normal"/>
  <arg name="sync_out_selector" default="SyncOut1"/>
  <arg name="sync_out_source" default="GPO"/>
  <arg name="line_selector" default="Line0"/>
  <arg name="line_mode" default="Input"/>
  <arg name="iris_mode" default="Continuous"/>
  <arg name="iris_auto_target" default="50"/>
  <arg name="iris_video_level_min" default="110"/>
  <arg name="iris_video_level_max" default="110"/>

  <include if="$(arg image_proc)" ns="$(arg name)" file="$(find tycho_launchers)/launch/image_proc.launch"/>
  <node name="$(arg name)" pkg="avt_vimba_camera" type="mono_camera_node" output="screen">
    <param name="guid" value="$(arg guid)"/>
    <param name="ip" value="$(arg ip)"/>
    <param name="camera_info_url" value="$(arg camera_info_url)"/>
    <param name="frame_id" value="$(arg frame_id)"/>
    <param name="use_measurement_time" value="$(arg use_measurement_time)"/>
    <param name="ptp_offset" value="$(arg ptp_offset)"/>
    <param name="print_all_features" value="$(arg print_all_features)"/>
    <param name="acquisition_mode" value="$(arg acquisition_mode)"/>
    <param name="acquisition_rate" value="$(arg acquisition_rate)"/>
    <param name="trigger_source" value="$(arg trigger_source)"/>
    <param name="trigger_mode" value="$(arg trigger_mode)"/>
    <param name="trigger_selector" value="$(arg trigger_selector)"/>
    <param name="trigger_activation" value="$(arg trigger_activation)"/>
    <param name="trigger_delay" value="$(arg trigger_delay)"/>
    <param name="exposure" value="$(arg exposure)"/>
    <param name="exposure_auto" value="$(arg exposure_auto)"/>
    <param name="exposure_auto_alg" value="$(arg exposure_auto_alg)"/>
    <param name="exposure_auto_tol" value="$(arg exposure_auto_tol)"/>
    <param name="exposure_auto_max" value="$(arg exposure_auto_max)"/>
    <param name="exposure_auto_min" value="$(arg exposure_auto_min)"/>
    <param name="exposure_auto_outliers" value="$(arg exposure_auto_outliers)"/>
    <param name="exposure_auto_rate" value="$(arg exposure_auto_rate)"/>
    <param name="exposure_auto_target" value="$(arg exposure_auto_target)"/>
    <param name="gain" value="$(arg gain)"/>
    <param name="gain_auto" value="$(arg gain_auto)"/>
    <param name="gain_auto_adjust_tol" value="$(arg gain_auto_adjust_tol)"/>
    <param name="gain_auto_max" value="$(arg gain_auto_max)"/>
    <param name="gain_auto_min" value="$(arg gain_auto_min)"/>
    <param name="gain_auto_outliers" value="$(arg gain_auto_outliers)"/>
    <param name="gain_auto_rate" value="$(arg gain_auto_rate)"/>
    <param name="gain_auto_target" value="$(arg gain_auto_target)"/>
    <param name="balance_ratio_abs" value="$(arg balance_ratio_abs)"/>
    <param name="balance_ratio_selector" value="$(arg balance_ratio_selector)"/>
    <param name="whitebalance_auto" value="$(arg whitebalance_auto)"/>
    <param name="whitebalance_auto_tol" value="$(arg whitebalance_auto_tol)"/>
    <param name="whitebalance_auto_rate" value="$(arg whitebalance_auto_rate)"/>
    <param name="binning_x" value="$(arg binning_x)"/>
    <param name="binning_y" value="$(arg binning_y)"/>
    <param name="decimation_x" value="$(arg decimation_x)"/>
    <param name="decimation_y" value="$(arg decimation_y)"/>
    <param name="width" value="$(arg width)"/>
    <param name="height" value="$(arg height)"/>
    <param name="offset_x" value="$(arg offset_x)"/>
    <param name="offset_y" value="$(arg offset_y)"/>
    <param name="pixel_format" value="$(arg pixel_format)"/>
    <param name="stream_bytes_per_second" value="$(arg stream_bytes_per_second)"/>
    <param name="ptp_mode" value="$(arg ptp_mode)"/>
    <param name="sync_in_selector" value="$(arg sync_in_selector)"/>
    <param name="sync_out_polarity" value="$(arg sync_out_polarity)"/>
    <param name="sync_out_selector" value="$(arg sync_out_selector)"/>
    <param name="sync_out_source" value="$(arg sync_out_source)"/>
    <param name="line_selector" value="$(arg line_selector)"/>
    <param name="line_mode" value="$(arg line_mode)"/>
    <param name="iris_mode" value="$(arg iris_mode)"/>
    <param name="iris_auto_target" value="$(arg iris_auto_target)"/>
    <param name="iris_video_level_min" value="$(arg iris_video_level_min)"/>
    <param name="iris_video_level_max" value="$(arg iris_video_level_max)"/>
  </node>
</launch>
