<!-- Jaw task 'rest': rest posture, closers at 0.04 % under gravity (spec §8 R).
     The jaw node (data/jaw/tasks/rest.yaml: solver, step, head rotation, passive scales) driven by the task's
     excitation bag (data/bags/jaw_rest.bag, written from the same timelines by data/jaw/make_bags.py). The node
     holds t = 0 until the bag's first message and stops after the task's 1.0 s; roslaunch then shuts down.
       roslaunch tessera jaw_rest.launch   (record: rosbag record -O out.bag /jaw/incisor_point /tf ...) -->
<launch>
  <arg name="task" default="$(find tessera)/data/jaw/tasks/rest.yaml"/>
  <arg name="bag" default="$(find tessera)/data/bags/jaw_rest.bag"/>
  <arg name="realtime_factor" default="1.0"/>

  <node pkg="tessera" type="jaw" name="jaw" output="screen" required="true">
    <param name="task" value="$(arg task)"/>
    <param name="duration_s" value="1.0"/>
    <param name="realtime_factor" value="$(arg realtime_factor)"/>
  </node>

  <node pkg="rosbag" type="play" name="excitation" args="--quiet --delay=1.0 --rate=$(arg realtime_factor) $(arg bag)"/>
</launch>
