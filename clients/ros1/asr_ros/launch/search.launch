<launch>
  <!-- The robot bridge, the SearchScenes action (each goal an ASR session on server_url whose
       robot is this bridge) and the session monitor (events, rviz markers, tf). -->
  <arg name="server_url" default="http://127.0.0.1:8080"/>
  <arg name="bridge_host" default="127.0.0.1"/>
  <arg name="bridge_port" default="8091"/>
  <arg name="config" default="$(find asr_ros)/config/bridge.yaml"/>
  <include file="$(find asr_ros)/launch/robot_bridge.launch">
    <arg name="host" value="$(arg bridge_host)"/>
    <arg name="port" value="$(arg bridge_port)"/>
    <arg name="config" value="$(arg config)"/>
  </include>
  <node name="search_scenes" pkg="asr_ros" type="search_scenes" output="screen">
    <param name="server_url" value="$(arg server_url)"/>
    <param name="robot_url" value="http://$(arg bridge_host):$(arg bridge_port)"/>
  </node>
  <node name="session_monitor" pkg="asr_ros" type="session_monitor" output="screen">
    <param name="server_url" value="$(arg server_url)"/>
  </node>
</launch>
