<launch>
  <!-- Test fixture: the built-in fusion alone, with ukf_tycho.yaml, fed by the test itself. -->
  <node pkg="tycho_fusion" type="fusion" name="fusion" output="screen" clear_params="true">
    <rosparam command="load" file="$(find tycho_launchers)/config/ukf_tycho.yaml"/>
  </node>
</launch>
