<!-- The default scene: a soft block probed by a sphere whose motion is played from a bag.
     roslaunch tessera tissue_probe.launch output_dir:=/tmp/out
     The bag player is required: when the motion ends, roslaunch shuts everything down.
     `speed` slows the bag and the simulation together (simulated seconds per wall second), so the
     simulation sees the tool motion at its recorded pace on a machine that cannot step the scene in
     real time; the summary reports the achieved real-time factor. -->
<launch>
  <arg name="scene" default="$(find tessera)/data/scenes/tissue_probe.yaml"/>
  <arg name="bag" default="$(find tessera)/data/bags/probe_press.bag"/>
  <arg name="output_dir" default=""/>
  <arg name="speed" default="0.25"/>
  <arg name="bag_delay_s" default="1.0"/>

  <node pkg="tessera" type="tessera_sim" name="tessera_sim" output="screen" required="true">
    <param name="scene" value="$(arg scene)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
    <param name="realtime_factor" value="$(arg speed)"/>
  </node>

  <node pkg="rosbag" type="play" name="tool_motion" required="true"
        args="--quiet --rate=$(arg speed) --delay=$(arg bag_delay_s) $(arg bag)"/>
</launch>
