<launch>
  <!-- image_proc for one camera, included inside the camera's namespace (where its driver publishes
       image_raw and camera_info) by mono_camera.launch (the Vimba cameras) and camera_source.launch (the
       simulated ones): debayers and rectifies into image_mono, image_color, image_rect (mono8) and
       image_rect_color (bgr8), each computed only while something subscribes to it. -->
  <arg name="respawn" default="false" doc="true: started again if it dies (camera_source.launch, for image_publisher: at the end of a video file it sends one empty image, on which Debian's image_proc aborts)"/>
  <node pkg="image_proc" type="image_proc" name="image_proc" respawn="$(arg respawn)"/>
</launch>
