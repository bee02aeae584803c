<launch>
  <!-- Where one camera's images come from, included inside namespace camera_<index> by
       camera_pipeline.launch and camera_calibration_pipeline.launch: camera/image_rect (mono8),
       camera/image_rect_color (bgr8) and camera/camera_info, rectified by image_proc from the camera's
       raw images (camera/image_raw and camera/camera_info, from the driver, the simulator or
       image_publisher). -->
  <arg name="index" doc="camera index: 0, 1 or 2"/>
  <arg name="camera" doc="vimba (the real camera driver and image_proc) | sim (the simulated arena, started once elsewhere) | video (a video file or a webcam per camera, through image_publisher)"/>
  <arg name="camera_output" default="raw" doc="sim: raw (Bayer images with lens distortion, rectified here by image_proc) | rectified (drawn rectified, no image_proc)"/>
  <arg name="videos" default="" doc="video: comma-separated, one per camera index: a video file, or a webcam's device (/dev/video0) or number"/>
  <arg name="video_fps" default="15" doc="video: frames published per second"/>
  <arg name="camera_info_dir" default="$(find tycho_launchers)/config"
       doc="video: directory of camera_INDEX_calibration.yaml, the intrinsics camera_calibration made of that camera (the video's camera)"/>
  <arg name="video_dir" default="" doc="non-empty: write this camera's debayered images to VIDEO_DIR/camera_INDEX.mkv (lossless; camera:=video plays it back); needs raw images (vimba, or sim with camera_output raw)"/>

  <include if="$(eval camera == 'vimba')" file="$(find tycho_launchers)/launch/mono_camera_$(arg index).launch"/>
  <group if="$(eval camera == 'video')">
    <!-- Named "camera": image_publisher publishes on its private image_raw and camera_info. -->
    <node pkg="image_publisher" type="image_publisher" name="camera" output="screen"
          args="$(eval (videos.split(',') + [''] * 3)[int(index)].strip())">
      <param name="publish_rate" value="$(arg video_fps)"/>
      <param name="frame_id" value="camera_$(arg index)"/>
      <param name="camera_info_url" value="file://$(arg camera_info_dir)/camera_$(arg index)_calibration.yaml"/>
    </node>
  </group>
  <!-- (mono_camera.launch runs image_proc itself, for the Vimba cameras.) -->
  <include if="$(eval camera == 'video' or (camera == 'sim' and camera_output == 'raw'))" ns="camera"
           file="$(find tycho_launchers)/launch/image_proc.launch">
    <arg name="respawn" value="$(eval camera == 'video')"/>
  </include>
  <node if="$(eval video_dir != '')" pkg="tycho_recorder" type="video_writer" name="video_writer" output="screen">
    <param name="output" value="$(arg video_dir)/camera_$(arg index).mkv"/>
    <param name="fps" value="$(arg video_fps)"/>
  </node>
</launch>
