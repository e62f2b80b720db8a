<!-- The default scene: a soft block probed by a sphere whose motion is played from a bag.
     roslaunch tessera tissue_probe.launch output_dir:=/tmp/out
     The bag player is required: when the motion ends, roslaunch shuts everything down.
     `speed` slows the bag and the simulation together (simulated seconds per wall second); the summary
     reports the achieved real-time factor. The tissue steps on its own thread (tissue_threading
     real_time), so the wrench ticks keep the wall-clock pace, 1 kHz at speed 1, under SCHED_FIFO
     (haptic_priority; 0 = time-shared), while the tissue hands over at the steps it finishes (about
     300 Hz of its 500 Hz on one free core; fewer, with longer steps, on a loaded machine). With
     tissue_threading inline the run is deterministic but a tick with a tissue step takes ~3 ms, so
     use speed 0.25 or less. -->
<launch>
  <arg name="scene" default="$(find tessera)/data/scenes/tissue_probe.yaml"/>
  <arg name="bag" default="$(find tessera)/data/bags/probe_press.bag"/>
  <arg name="output_dir" default=""/>
  <arg name="speed" default="1.0"/>
  <arg name="tissue_threading" default="real_time"/>
  <arg name="haptic_priority" default="80"/>
  <arg name="bag_delay_s" default="1.0"/>

  <node pkg="tessera" type="tessera_sim" name="tessera_sim" output="screen" required="true">
    <param name="scene" value="$(arg scene)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
    <param name="realtime_factor" value="$(arg speed)"/>
    <param name="tissue_threading" value="$(arg tissue_threading)"/>
    <param name="haptic_priority" value="$(arg haptic_priority)"/>
  </node>

  <node pkg="rosbag" type="play" name="tool_motion" required="true"
        args="--quiet --rate=$(arg speed) --delay=$(arg bag_delay_s) $(arg bag)"/>
</launch>
