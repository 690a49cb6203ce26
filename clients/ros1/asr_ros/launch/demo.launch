<launch>
  <!-- The demo without a real robot: `asr-server sim-robot` of an environment of the database
       db, the ROS side of that simulated MILD (move_base, PTU, detector, tf), and search.launch
       on top. The ASR server itself runs apart (make run). rviz:=true opens rviz. -->
  <arg name="db"/>
  <arg name="server_url" default="http://127.0.0.1:8080"/>
  <arg name="environment" default="story_1"/>
  <arg name="start" default="-1.1,-0.34,1.9199,0,-0.6109"/>
  <arg name="seed" default="1"/>
  <arg name="detector" default="original"/>
  <arg name="sim_port" default="8090"/>
  <arg name="bridge_port" default="8091"/>
  <arg name="seconds_per_goal" default="0"/>
  <arg name="rviz" default="false"/>
  <node name="sim_robot" pkg="asr_ros" type="asr_server_process" output="screen" required="true"
        args="sim-robot --db $(arg db) --environment $(arg environment) --port $(arg sim_port)
              --start $(arg start) --seed $(arg seed) --detector $(arg detector)"/>
  <node name="sim_mild" pkg="asr_ros" type="sim_mild" output="screen">
    <param name="sim_url" value="http://127.0.0.1:$(arg sim_port)"/>
    <param name="seconds_per_goal" value="$(arg seconds_per_goal)"/>
  </node>
  <include file="$(find asr_ros)/launch/search.launch">
    <arg name="server_url" value="$(arg server_url)"/>
    <arg name="bridge_port" value="$(arg bridge_port)"/>
  </include>
  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find asr_ros)/rviz/asr.rviz"/>
</launch>
