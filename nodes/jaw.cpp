// jaw — the ROS adapter of tessera::rigid::JawSimulator (jaw/larynx forward dynamics). No physics here.
//
// Parameters (private):
//   ~task              jaw task file (data/jaw/tasks/*.yaml, required): solver, dt_s, max_substep_s, head
//                      rotation and passive-tension scales. Its excitation programme is not played here: the
//                      excitations come in on the topic below (e.g. from data/bags/jaw_<task>.bag, written
//                      from the same timelines by data/jaw/make_bags.py).
//   ~duration_s        stop (exit 0) after this much simulated time; 0 = run until shut down (default 0)
//   ~realtime_factor   simulated seconds per wall second (default 1; 0 = as fast as possible)
//   ~publish_period_s  simulated time between publications (default 0.01)
//   ~wait_for_excitation  hold the simulation at t = 0 until the first valid excitation message (default
//                      true), so that a played bag's t = 0 is the simulation's t = 0
//   ~world_frame       tf frame of the (head-upright) world, default "world"
//   ~max_substep_s     sub-step bound (default: the task's, at most 0.25 ms, so that any excitation a
//                      message can carry, e.g. every muscle at 100 % at once, stays stable with Bullet's
//                      explicit force elements; see SimOptions::max_substep_s)
//
// Subscribes /jaw/muscle_excitation (std_msgs/Float64MultiArray), named layout:
//   layout.dim[0].label  comma-separated names, each a muscle ("r_AT", "l_ILP", "TA"), a bilateral pair
//                        ("AT") or a functional group ("closers", "openers", "hyoid_elevators",
//                        "hyoid_depressors", "suprahyoid"); see data/jaw/jaw_muscles.yaml
//   layout.dim[0].size   the number of names, = data.size() (dim[0].stride is not used)
//   data[i]              excitation of names[i], in [0, 1]
//   Names are applied in order (a later name overrides an earlier one for the muscles they share); muscles
//   not named keep their excitation. A malformed message (no dimension, size mismatch, unknown name, value
//   outside [0, 1] or not a number) is dropped whole with a warning (throttled); the last good excitations
//   are kept.
// Publishes, stamped with the simulated time, every ~publish_period_s:
//   tf2  world → skull (the head rotation) and world → sternum; skull → mandible, hyoid, thyroid, cricoid
//        (the URDF link frames of data/jaw/jaw.urdf)
//   /jaw/incisor_point      geometry_msgs/PoseStamped, frame skull: the lower mid-incisor point, oriented as
//                           the mandible's link frame
//   /jaw/muscle_forces      std_msgs/Float64MultiArray, tension per muscle [N]; dim[0].label = the muscle
//   /jaw/muscle_lengths     names comma-separated (the model's order), size = stride = 45; lengths in m
//   /jaw/<c>/reaction       geometry_msgs/WrenchStamped, frame skull: the reaction of constraint <c> on its
//                           body, torque about the constraint point; <c> = tmj_right, tmj_left, fossa_right,
//                           fossa_left, bite, bite_molar_right, bite_molar_left, cricothyroid
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>
#include <tf2_ros/transform_broadcaster.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>
#include <thread>

#include "tessera/common/error.hpp"
#include "tessera/rigid/jaw_model.hpp"
#include "tessera/rigid/jaw_task.hpp"

namespace {

using tessera::rigid::JawModel;
using tessera::rigid::JawSimulator;
using tessera::rigid::JawTask;

std::vector<std::string> split_labels(const std::string& label) {
  std::vector<std::string> out;
  std::stringstream ss(label);
  std::string name;
  while (std::getline(ss, name, ',')) out.push_back(name);
  return out;
}

std_msgs::Float64MultiArray named_array(const std::string& label, const Eigen::VectorXd& v) {
  std_msgs::Float64MultiArray m;
  m.layout.dim.resize(1);
  m.layout.dim[0].label = label;
  m.layout.dim[0].size = m.layout.dim[0].stride = static_cast<std::uint32_t>(v.size());
  m.data.assign(v.data(), v.data() + v.size());
  return m;
}

geometry_msgs::Transform to_msg(const Eigen::Isometry3d& T) {
  geometry_msgs::Transform t;
  const Eigen::Quaterniond q(T.linear());
  t.translation.x = T.translation().x(), t.translation.y = T.translation().y(), t.translation.z = T.translation().z();
  t.rotation.w = q.w(), t.rotation.x = q.x(), t.rotation.y = q.y(), t.rotation.z = q.z();
  return t;
}

class JawNode {
 public:
  JawNode(ros::NodeHandle& nh, ros::NodeHandle& pnh, const JawModel& model, const JawTask& task)
      : model_(model), task_(task), sim_(model, task.options) {
    for (const auto& [name, scale] : task.passive_scale) sim_.set_passive_scale(name, scale);
    duration_s_ = pnh.param("duration_s", 0.0);
    realtime_factor_ = pnh.param("realtime_factor", 1.0);
    publish_period_s_ = pnh.param("publish_period_s", 0.01);
    started_ = !pnh.param("wait_for_excitation", true);
    world_frame_ = pnh.param("world_frame", std::string("world"));
    for (const std::string& n : model.muscle_names()) muscle_label_ += (muscle_label_.empty() ? "" : ",") + n;
    incisor_pub_ = nh.advertise<geometry_msgs::PoseStamped>("/jaw/incisor_point", 100);
    forces_pub_ = nh.advertise<std_msgs::Float64MultiArray>("/jaw/muscle_forces", 100);
    lengths_pub_ = nh.advertise<std_msgs::Float64MultiArray>("/jaw/muscle_lengths", 100);
    for (const std::string& c : sim_.constraint_names())
      reaction_pubs_.push_back(nh.advertise<geometry_msgs::WrenchStamped>("/jaw/" + c + "/reaction", 100));
    excitation_sub_ = nh.subscribe("/jaw/muscle_excitation", 100, &JawNode::on_excitation, this);
  }

  // Paces steps of dt_s against the wall clock until shutdown or ~duration_s; false if the simulation failed.
  bool run() {
    const double dt = task_.dt_s;
    const long every = std::max(1L, std::lround(publish_period_s_ / dt));
    long steps = 0;
    auto wall0 = std::chrono::steady_clock::now();
    while (ros::ok()) {
      ros::spinOnce();
      if (!started_) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        wall0 = std::chrono::steady_clock::now();
        continue;
      }
      if (duration_s_ > 0.0 && sim_.time_s() >= duration_s_ - 1e-9) break;
      if (realtime_factor_ > 0.0)
        std::this_thread::sleep_until(wall0 + std::chrono::duration<double>((steps + 1) * dt / realtime_factor_));
      try {
        sim_.step(dt);
      } catch (const tessera::Error& e) {
        ROS_ERROR("jaw: %s", e.what());
        return false;
      }
      if (++steps % every == 0) publish();
    }
    return true;
  }

 private:
  void on_excitation(const std_msgs::Float64MultiArray::ConstPtr& m) {
    try {
      if (m->layout.dim.empty()) throw tessera::Error("layout.dim is empty (expected dim[0].label = names)");
      const std::vector<std::string> names = split_labels(m->layout.dim[0].label);
      if (m->layout.dim[0].size != names.size() || names.size() != m->data.size())
        throw tessera::Error("layout.dim[0] names " + std::to_string(names.size()) + " entries, size says " +
                             std::to_string(m->layout.dim[0].size) + ", data has " + std::to_string(m->data.size()));
      sim_.excitations().set(names, m->data);
      started_ = true;
    } catch (const tessera::Error& e) {
      ROS_WARN_THROTTLE(1.0, "jaw: rejected muscle excitation (keeping the last good one): %s", e.what());
    }
  }

  void publish() {
    ros::Time stamp;
    stamp.fromSec(sim_.time_s());
    const Eigen::Isometry3d T_skull_world = sim_.T_world_skull().inverse();
    const int skull = model_.body("skull"), mandible = model_.body("mandible");
    std::vector<geometry_msgs::TransformStamped> tfs;
    auto add_tf = [&](const std::string& parent, const std::string& child, const Eigen::Isometry3d& T) {
      geometry_msgs::TransformStamped t;
      t.header.stamp = stamp;
      t.header.frame_id = parent;
      t.child_frame_id = child;
      t.transform = to_msg(T);
      tfs.push_back(t);
    };
    for (std::size_t b = 0; b < model_.bodies.size(); ++b) {
      const Eigen::Isometry3d T_world_link = sim_.T_world_link(static_cast<int>(b));
      if (model_.bodies[b].fixed)
        add_tf(world_frame_, model_.bodies[b].name, T_world_link);
      else
        add_tf(model_.bodies[skull].name, model_.bodies[b].name, T_skull_world * T_world_link);
    }
    tf_.sendTransform(tfs);

    geometry_msgs::PoseStamped p;
    p.header.stamp = stamp;
    p.header.frame_id = model_.bodies[skull].name;
    const Eigen::Vector3d incisor = sim_.lower_incisor_skull_m();
    const Eigen::Quaterniond q((T_skull_world * sim_.T_world_link(mandible)).linear());
    p.pose.position.x = incisor.x(), p.pose.position.y = incisor.y(), p.pose.position.z = incisor.z();
    p.pose.orientation.w = q.w(), p.pose.orientation.x = q.x(), p.pose.orientation.y = q.y(), p.pose.orientation.z = q.z();
    incisor_pub_.publish(p);
    forces_pub_.publish(named_array(muscle_label_, sim_.muscle_forces_N()));
    lengths_pub_.publish(named_array(muscle_label_, sim_.muscle_lengths_m()));

    const std::vector<tessera::rigid::Wrench>& reactions = sim_.constraint_reactions();
    for (std::size_t k = 0; k < reactions.size(); ++k) {
      geometry_msgs::WrenchStamped w;
      w.header = p.header;
      const Eigen::Vector3d f = T_skull_world.linear() * reactions[k].force_N;
      const Eigen::Vector3d t = T_skull_world.linear() * reactions[k].torque_Nm;
      w.wrench.force.x = f.x(), w.wrench.force.y = f.y(), w.wrench.force.z = f.z();
      w.wrench.torque.x = t.x(), w.wrench.torque.y = t.y(), w.wrench.torque.z = t.z();
      reaction_pubs_[k].publish(w);
    }
  }

  const JawModel& model_;
  const JawTask& task_;
  JawSimulator sim_;
  double duration_s_ = 0.0, realtime_factor_ = 1.0, publish_period_s_ = 0.01;
  bool started_ = false;
  std::string world_frame_, muscle_label_;
  ros::Publisher incisor_pub_, forces_pub_, lengths_pub_;
  std::vector<ros::Publisher> reaction_pubs_;
  ros::Subscriber excitation_sub_;
  tf2_ros::TransformBroadcaster tf_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "jaw");
  ros::NodeHandle nh, pnh("~");
  std::string task_file;
  if (!pnh.getParam("task", task_file)) {
    ROS_FATAL("jaw: parameter ~task (a jaw task file) is required");
    return 2;
  }
  try {
    const JawModel model = tessera::rigid::load_default_jaw_model();
    JawTask task = tessera::rigid::load_jaw_task(task_file);
    task.options.max_substep_s = pnh.param("max_substep_s", std::min(task.options.max_substep_s, 0.25e-3));
    JawNode node(nh, pnh, model, task);
    ROS_INFO("jaw: task %s (%s, dt %.3g ms)", task.name.c_str(), tessera::rigid::solver_name(task.options.solver),
             task.dt_s * 1e3);
    return node.run() ? 0 : 1;
  } catch (const tessera::Error& e) {
    ROS_FATAL("jaw: %s", e.what());
    return 2;
  }
}
