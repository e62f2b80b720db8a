<!-- Jaw task 'protrusion': midline protrusion, inferior lateral pterygoids alone (spec §8 PR).
     The jaw node (data/jaw/tasks/protrusion.yaml: solver, step, head rotation, passive scales) driven by the task's
     excitation bag (data/bags/jaw_protrusion.bag, written from the same timelines by data/jaw/make_bags.py). The node
     holds t = 0 until the bag's first message and stops after the task's 1.5 s; roslaunch then shuts down.
       roslaunch tessera jaw_protrusion.launch   (record: rosbag record -O out.bag /jaw/incisor_point /tf ...) -->
<launch>
  <arg name="task" default="$(find tessera)/data/jaw/tasks/protrusion.yaml"/>
  <arg name="bag" default="$(find tessera)/data/bags/jaw_protrusion.bag"/>
  <arg name="realtime_factor" default="1.0"/>

  <node pkg="tessera" type="jaw" name="jaw" output="screen" required="true">
    <param name="task" value="$(arg task)"/>
    <param name="duration_s" value="1.5"/>
    <param name="realtime_factor" value="$(arg realtime_factor)"/>
  </node>

  <node pkg="rosbag" type="play" name="excitation" args="--quiet --delay=1.0 --rate=$(arg realtime_factor) $(arg bag)"/>
</launch>
