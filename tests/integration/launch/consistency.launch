<launch>
  <!-- Test fixture: the consistency monitor alone, on the shipped arena's cameras, fed by the test itself. -->
  <node pkg="tycho_monitor" type="consistency" name="consistency" output="screen" clear_params="true"/>
</launch>
