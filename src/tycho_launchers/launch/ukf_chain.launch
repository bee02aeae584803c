<launch>
  <!-- robot_localization fusion of tag `tag`, then (recursively) of every tag up to `last_tag`: one
       ukf_localization_node named ukf_se in namespace epuck_<j> per tag, as the original's 50 blocks.
       Included by multi_camera.launch with tag:=first_tag. -->
  <arg name="tag" doc="tag ID of this filter"/>
  <arg name="last_tag" doc="last tag ID of the chain"/>
  <arg name="config" doc="YAML of the robot_localization parameters"/>
  <node pkg="robot_localization" type="ukf_localization_node" name="ukf_se" ns="epuck_$(arg tag)"
        clear_params="true" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="base_link_frame" value="base_link_$(arg tag)"/>
    <remap from="camera_0/odom" to="/camera_0/epuck_$(arg tag)/odom"/>
    <remap from="camera_1/odom" to="/camera_1/epuck_$(arg tag)/odom"/>
    <remap from="camera_2/odom" to="/camera_2/epuck_$(arg tag)/odom"/>
  </node>
  <include if="$(eval int(tag) &lt; int(last_tag))" file="$(find tycho_launchers)/launch/ukf_chain.launch">
    <arg name="tag" value="$(eval int(tag) + 1)"/>
    <arg name="last_tag" value="$(arg last_tag)"/>
    <arg name="config" value="$(arg config)"/>
  </include>
</launch>
