<launch>
  <!-- The robot bridge alone: serves the ASR robot protocol on host:port for this robot.
       Topic, action and frame names: config (a YAML file of the node's private parameters). -->
  <arg name="host" default="127.0.0.1"/>
  <arg name="port" default="8091"/>
  <arg name="config" default="$(find asr_ros)/config/bridge.yaml"/>
  <node name="robot_bridge" pkg="asr_ros" type="robot_bridge" output="screen" required="true">
    <rosparam file="$(arg config)" command="load"/>
    <param name="listen/host" value="$(arg host)"/>
    <param name="listen/port" value="$(arg port)"/>
  </node>
</launch>
