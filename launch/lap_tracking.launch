<!-- Laparoscopic video tool tracking: endoscope_camera renders the box-trainer scene with the
     instrument driven by a bag of trocar-constrained motion (data/bags/lap_sweep.bag, on
     tessera/instrument/pose_cmd), tool_tracker publishes the tracked tip (tool/pose, and tool/pose_filtered) beside the
     rendered ground truth (laparoscope/tool_tip_ground_truth). roslaunch ends when the bag ends.
       roslaunch tessera lap_tracking.launch [noise_sd_levels:=2 defocus_sigma_px:=0.7 rate_Hz:=10] -->
<launch>
  <arg name="rate_Hz" default="10.0"/>
  <arg name="noise_sd_levels" default="2.0"/>
  <arg name="defocus_sigma_px" default="0.7"/>
  <arg name="bag" default="$(find tessera)/data/bags/lap_sweep.bag"/>
  <node pkg="tessera" type="endoscope_camera" name="endoscope_camera" output="screen">
    <param name="rate_Hz" value="$(arg rate_Hz)"/>
    <param name="noise_sd_levels" value="$(arg noise_sd_levels)"/>
    <param name="defocus_sigma_px" value="$(arg defocus_sigma_px)"/>
  </node>
  <node pkg="tessera" type="tool_tracker" name="tool_tracker" output="screen">
    <param name="temporal_filter" value="true"/>
  </node>
  <node pkg="rosbag" type="play" name="tool_motion" required="true" args="--quiet --delay=1.0 $(arg bag)"/>
</launch>
