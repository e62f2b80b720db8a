<!-- Hysteroscopy: the uterine cavity with distension fluid, a hysteroscope whose motion and valve/pump
     commands are played from a bag (enter, sweep, touch the fundus, withdraw).
     roslaunch tessera hysteroscopy.launch output_dir:=/tmp/out
     The bag player is required: when the bag ends, roslaunch shuts everything down. `speed` slows
     the bag and the simulation together (simulated seconds per wall second), so the scene sees the
     motion and the commands at their recorded pace on a machine that cannot step it in real time;
     summary.yaml reports the achieved real-time factor. The fluid runs on its own thread and the
     main loop never waits for it (fluid_threading real_time). The tissue steps inline by default,
     which at speed 0.1 keeps every wrench tick on time and the run reproducible; at speed 1 use
     tissue_threading:=real_time (the tissue on its own thread, handing over at the steps it finishes)
     and haptic_priority:=80 (SCHED_FIFO wrench ticks; 0 = time-shared): the wrench ticks then keep
     1 kHz of wall clock on average. The scope frames are rendered inline by default (13 ms every
     200 ms on the wrench ticks' thread, delaying the ticks behind it, which catch up after; the same
     frames at the same ticks in every run); view_threading:=real_time renders them on their own thread,
     shown at the first tick after each is done, so the wrench ticks never wait for a frame. -->
<launch>
  <arg name="scene" default="$(find tessera)/data/scenes/hysteroscopy.yaml"/>
  <arg name="bag" default="$(find tessera)/data/bags/hysteroscope_survey.bag"/>
  <arg name="output_dir" default=""/>
  <arg name="speed" default="0.1"/>
  <arg name="bag_delay_s" default="1.0"/>
  <arg name="fluid_threading" default="real_time"/>
  <arg name="tissue_threading" default="inline"/>
  <arg name="view_threading" default="inline"/>
  <arg name="haptic_priority" default="0"/>

  <node pkg="tessera" type="tessera_sim" name="tessera_sim" output="screen" required="true">
    <param name="scene" value="$(arg scene)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
    <param name="realtime_factor" value="$(arg speed)"/>
    <param name="fluid_threading" value="$(arg fluid_threading)"/>
    <param name="tissue_threading" value="$(arg tissue_threading)"/>
    <param name="view_threading" value="$(arg view_threading)"/>
    <param name="haptic_priority" value="$(arg haptic_priority)"/>
  </node>

  <node pkg="rosbag" type="play" name="scope_motion" required="true"
        args="--quiet --rate=$(arg speed) --delay=$(arg bag_delay_s) $(arg bag)"/>
</launch>
