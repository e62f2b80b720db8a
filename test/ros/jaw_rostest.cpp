// rostest: the jaw node's rest result, driven by the rest task's excitation bag, equals the in-process
// run of the same task, and malformed excitation messages are dropped whole (logged) without stopping
// the node or changing its excitations, and an extreme valid drive (every group at 100 %) keeps it running.
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <std_msgs/Float64MultiArray.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include "tessera/rigid/jaw_model.hpp"
#include "tessera/rigid/jaw_task.hpp"

namespace {

struct Inbox {
  std::mutex mutex;
  std::vector<geometry_msgs::PoseStamped> incisor;
  std_msgs::Float64MultiArray forces;
  std::vector<std::string> warnings;
};
Inbox inbox;

void on_incisor(const geometry_msgs::PoseStamped::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.incisor.push_back(*m);
}
void on_forces(const std_msgs::Float64MultiArray::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.forces = *m;
}
void on_log(const rosgraph_msgs::Log::ConstPtr& m) {
  if (m->name != "/jaw" || m->level != rosgraph_msgs::Log::WARN) return;
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.warnings.push_back(m->msg);
}

std_msgs::Float64MultiArray excitation(const std::string& label, std::uint32_t size, std::vector<double> data) {
  std_msgs::Float64MultiArray m;
  m.layout.dim.resize(1);
  m.layout.dim[0].label = label;
  m.layout.dim[0].size = m.layout.dim[0].stride = size;
  m.data = std::move(data);
  return m;
}

TEST(JawNode, RestMatchesTheCoreRunAndSurvivesMalformedAndExtremeExcitations) {
  ros::NodeHandle nh, pnh("~");
  std::string task_file;
  ASSERT_TRUE(pnh.getParam("task", task_file));
  ros::Subscriber s1 = nh.subscribe("/jaw/incisor_point", 1000, on_incisor);
  ros::Subscriber s2 = nh.subscribe("/jaw/muscle_forces", 10, on_forces);
  ros::Subscriber s3 = nh.subscribe("/rosout", 100, on_log);
  ros::Publisher pub = nh.advertise<std_msgs::Float64MultiArray>("/jaw/muscle_excitation", 10);
  ros::AsyncSpinner spinner(1);
  spinner.start();
  const ros::WallTime connect_deadline = ros::WallTime::now() + ros::WallDuration(20.0);
  while (pub.getNumSubscribers() == 0 && ros::WallTime::now() < connect_deadline) ros::WallDuration(0.01).sleep();
  ASSERT_GT(pub.getNumSubscribers(), 0u) << "the jaw node did not subscribe";

  // Malformed: no layout; size field ≠ names; names ≠ data; an unknown name after a good one (all or
  // nothing: closers must not be set to 0.5); not a number; outside [0, 1].
  std_msgs::Float64MultiArray no_layout;
  no_layout.data = {0.5};
  pub.publish(no_layout);
  pub.publish(excitation("closers", 2, {0.5}));
  pub.publish(excitation("closers,openers", 2, {0.5}));
  pub.publish(excitation("closers,masseter", 2, {0.5, 0.1}));
  pub.publish(excitation("closers", 1, {std::numeric_limits<double>::quiet_NaN()}));
  pub.publish(excitation("closers", 1, {1.5}));
  // The node's warning (throttled to one a second) can go out before this node's /rosout connection
  // to it is up, and would then never be seen: the layout-less message is sent again every 1.2 s
  // until a warning arrives.
  bool warned = false;
  const ros::WallTime warn_deadline = ros::WallTime::now() + ros::WallDuration(10.0);
  ros::WallTime resend = ros::WallTime::now() + ros::WallDuration(1.2);
  while (!warned && ros::WallTime::now() < warn_deadline) {
    {
      std::lock_guard<std::mutex> l(inbox.mutex);
      for (const std::string& w : inbox.warnings) warned |= w.find("rejected muscle excitation") != std::string::npos;
    }
    if (!warned && ros::WallTime::now() > resend) pub.publish(no_layout), resend += ros::WallDuration(1.2);
    ros::WallDuration(0.01).sleep();
  }
  EXPECT_TRUE(warned) << "no warning for the malformed excitations";

  // The bag (closers at 0.04 %) starts the simulation; wait for the incisor point at t = 1 s.
  geometry_msgs::PoseStamped at_1s;
  bool got = false;
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(40.0);
  while (!got && ros::WallTime::now() < deadline) {
    {
      std::lock_guard<std::mutex> l(inbox.mutex);
      for (const auto& p : inbox.incisor)
        if (std::fabs(p.header.stamp.toSec() - 1.0) < 1e-6) at_1s = p, got = true;
    }
    ros::WallDuration(0.01).sleep();
  }
  ASSERT_TRUE(got) << "no incisor point stamped t = 1 s";

  const tessera::rigid::JawModel model = tessera::rigid::load_default_jaw_model();
  tessera::rigid::JawTask task = tessera::rigid::load_jaw_task(task_file);
  double max_substep_s = 0.0;
  ASSERT_TRUE(pnh.getParam("max_substep_s", max_substep_s));  // the node's, from jaw.test
  task.options.max_substep_s = max_substep_s;
  const std::vector<tessera::rigid::TaskSample> ref = tessera::rigid::run_jaw_task(model, task);
  ASSERT_NEAR(ref.back().time_s, 1.0, 1e-9);
  const Eigen::Vector3d expected = ref.back().incisor_skull_m;
  const Eigen::Vector3d got_m(at_1s.pose.position.x, at_1s.pose.position.y, at_1s.pose.position.z);
  EXPECT_EQ(at_1s.header.frame_id, "skull");
  EXPECT_LT((got_m - expected).norm(), 1e-6) << "ROS " << got_m.transpose() << " vs core " << expected.transpose();
  // And it is the rest posture (3-5 mm gap), not the closing a wrongly accepted 'closers 0.5' would give.
  EXPECT_GT((got_m - model.upper_incisor_skull_m).norm(), 3e-3);

  {
    std::lock_guard<std::mutex> l(inbox.mutex);
    ASSERT_EQ(inbox.forces.layout.dim.size(), 1u);
    EXPECT_EQ(inbox.forces.layout.dim[0].size, 45u);
    EXPECT_EQ(inbox.forces.data.size(), 45u);
    EXPECT_EQ(inbox.forces.layout.dim[0].label.rfind("r_AT,l_AT,", 0), 0u);
    inbox.incisor.clear();
  }

  // An extreme but valid drive (every group at 100 %): the node keeps stepping and publishing finite poses.
  pub.publish(excitation("closers,openers,hyoid_elevators,hyoid_depressors", 4, {1.0, 1.0, 1.0, 1.0}));
  const ros::WallTime extreme_deadline = ros::WallTime::now() + ros::WallDuration(10.0);
  double last_stamp_s = 0.0;
  while (last_stamp_s < 1.5 && ros::WallTime::now() < extreme_deadline) {
    {
      std::lock_guard<std::mutex> l(inbox.mutex);
      for (const auto& p : inbox.incisor) {
        EXPECT_TRUE(std::isfinite(p.pose.position.x) && std::isfinite(p.pose.position.y) && std::isfinite(p.pose.position.z));
        last_stamp_s = std::max(last_stamp_s, p.header.stamp.toSec());
      }
    }
    ros::WallDuration(0.01).sleep();
  }
  EXPECT_GE(last_stamp_s, 1.5) << "the node stopped publishing under full drive";
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "jaw_rostest");
  return RUN_ALL_TESTS();
}
