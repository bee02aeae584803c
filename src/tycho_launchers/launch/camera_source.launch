<launch>
  <!-- Where one camera's images come from, included inside the camera's namespace by the per-camera
       launch files (camera_pipeline.launch and the calibrations'): camera/image_rect (mono8),
       camera/image_rect_color (bgr8) and camera/camera_info, rectified by image_proc from the camera's
       raw images (camera/image_raw and camera/camera_info, from the simulator or image_publisher; the
       Vimba driver, with its own image_proc, is started beside this by the cameras node, from the
       arena description). -->
  <arg name="index" doc="the camera's place in the arena description (0, 1, ...)"/>
  <arg name="name" doc="the camera's name in the arena description: its namespace and frame"/>
  <arg name="camera" doc="vimba (the real camera driver and image_proc, started by the cameras node) | sim (the simulated arena, started once elsewhere) | video (a video file or a webcam, through image_publisher)"/>
  <arg name="camera_output" default="raw" doc="sim: raw (Bayer images with lens distortion, rectified here by image_proc) | rectified (drawn rectified, no image_proc)"/>
  <arg name="video" default="" doc="video: a video file, or a webcam's device (/dev/video0) or number"/>
  <arg name="video_fps" default="15" doc="video: frames published per second"/>
  <arg name="intrinsics" default="" doc="video: camera_calibration's file of the video's camera"/>
  <arg name="video_dir" default="" doc="non-empty: write this camera's debayered images to VIDEO_DIR/NAME.mkv (lossless; camera:=video plays it back); needs raw images (vimba, or sim with camera_output raw)"/>

  <group if="$(eval camera == 'video')">
    <!-- Named "camera": image_publisher publishes on its private image_raw and camera_info. -->
    <node pkg="image_publisher" type="image_publisher" name="camera" output="screen" args="$(arg video)">
      <param name="publish_rate" value="$(arg video_fps)"/>
      <param name="frame_id" value="$(arg name)"/>
      <param name="camera_info_url" value="file://$(arg intrinsics)"/>
    </node>
  </group>
  <!-- (mono_camera.launch runs image_proc itself, for the Vimba cameras.) -->
  <include if="$(eval camera == 'video' or (camera == 'sim' and camera_output == 'raw'))" ns="camera"
           file="$(find tycho_launchers)/launch/image_proc.launch">
    <arg name="respawn" value="$(eval camera == 'video')"/>
  </include>
  <node if="$(eval video_dir != '')" pkg="tycho_recorder" type="video_writer" name="video_writer" output="screen">
    <param name="output" value="$(arg video_dir)/$(arg name).mkv"/>
    <param name="fps" value="$(arg video_fps)"/>
  </node>
</launch>
