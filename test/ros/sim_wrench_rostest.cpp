// rostest: tessera_sim's published wrench equals the core Simulation's for the same commands, and
// bad pose messages are rejected without disturbing the last good command.
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <rosgraph_msgs/Log.h>
#include <std_msgs/Bool.h>
#include <tessera/Step.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include "tessera/world/simulation.hpp"
#include "tessera/world/tool_command.hpp"

namespace {

struct Inbox {
  std::mutex mutex;
  geometry_msgs::WrenchStamped wrench;
  geometry_msgs::PoseStamped pose;
  std::vector<std::string> warnings;
  std::vector<std::int64_t> wrench_stamps_ns;
};

Inbox inbox;

void on_wrench(const geometry_msgs::WrenchStamped::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.wrench = *m;
  inbox.wrench_stamps_ns.push_back(static_cast<std::int64_t>(m->header.stamp.toNSec()));
}
void on_pose(const geometry_msgs::PoseStamped::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.pose = *m;
}
void on_log(const rosgraph_msgs::Log::ConstPtr& m) {
  if (m->name != "/tessera_sim" || m->level != rosgraph_msgs::Log::WARN) return;
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.warnings.push_back(m->msg);
}

// Calls ~step(n) and waits for the wrench and pose stamped with the new simulation time.
std::int64_t step(ros::ServiceClient& client, unsigned n) {
  tessera::Step srv;
  srv.request.steps = n;
  EXPECT_TRUE(client.call(srv));
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(10.0);
  while (ros::WallTime::now() < deadline) {
    {
      std::lock_guard<std::mutex> l(inbox.mutex);
      if (static_cast<std::int64_t>(inbox.wrench.header.stamp.toNSec()) == srv.response.sim_time_ns &&
          static_cast<std::int64_t>(inbox.pose.header.stamp.toNSec()) == srv.response.sim_time_ns)
        return srv.response.sim_time_ns;
    }
    ros::WallDuration(0.005).sleep();
  }
  ADD_FAILURE() << "no wrench/pose published for t = " << srv.response.sim_time_ns << " ns";
  return srv.response.sim_time_ns;
}

bool wait_for_warning(const std::string& needle) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(10.0);
  while (ros::WallTime::now() < deadline) {
    {
      std::lock_guard<std::mutex> l(inbox.mutex);
      for (const auto& w : inbox.warnings)
        if (w.find(needle) != std::string::npos) return true;
    }
    ros::WallDuration(0.01).sleep();
  }
  return false;
}

geometry_msgs::PoseStamped last_bag_pose(const std::string& bag_path) {
  rosbag::Bag bag(bag_path, rosbag::bagmode::Read);
  geometry_msgs::PoseStamped last;
  for (const auto& m : rosbag::View(bag)) {
    const auto p = m.instantiate<geometry_msgs::PoseStamped>();
    if (p) last = *p;
  }
  return last;
}

TEST(TesseraSim, PublishedWrenchMatchesCoreAndBadPosesAreRejected) {
  ros::NodeHandle nh, pnh("~");
  std::string scene_path, bag_path;
  ASSERT_TRUE(pnh.getParam("scene", scene_path));
  ASSERT_TRUE(pnh.getParam("bag", bag_path));
  const geometry_msgs::PoseStamped commanded = last_bag_pose(bag_path);

  ros::Subscriber ws = nh.subscribe("tessera/probe/wrench", 100, on_wrench);
  ros::Subscriber ps = nh.subscribe("tessera/probe/pose", 100, on_pose);
  ros::Subscriber ls = nh.subscribe("/rosout", 100, on_log);
  ros::Publisher bad = nh.advertise<geometry_msgs::PoseStamped>("tessera/probe/pose_cmd", 10);
  ros::ServiceClient step_client = nh.serviceClient<tessera::Step>("tessera_sim/step");
  ASSERT_TRUE(step_client.waitForExistence(ros::Duration(30.0)));
  const ros::WallTime connect_deadline = ros::WallTime::now() + ros::WallDuration(30.0);
  while ((ws.getNumPublishers() == 0 || ps.getNumPublishers() == 0) && ros::WallTime::now() < connect_deadline)
    ros::WallDuration(0.01).sleep();
  ASSERT_GT(ws.getNumPublishers(), 0u);
  ASSERT_GT(ps.getNumPublishers(), 0u);

  // Step one main step at a time until the bag's pose has reached the simulation: the step at which
  // it first shows is the step before which the command arrived.
  int steps_before_command = -1;
  for (int i = 0; i < 5000 && steps_before_command < 0; ++i) {
    step(step_client, 1);
    std::lock_guard<std::mutex> l(inbox.mutex);
    if (std::fabs(inbox.pose.pose.position.z - commanded.pose.position.z) < 1e-12) steps_before_command = i;
  }
  ASSERT_GE(steps_before_command, 0) << "the bag's tool pose never reached tessera_sim";

  // Bad commands: each must be rejected with a warning naming what is wrong.
  while (bad.getNumSubscribers() == 0) ros::WallDuration(0.01).sleep();
  geometry_msgs::PoseStamped nan_pose = commanded;
  nan_pose.pose.position.x = std::numeric_limits<double>::quiet_NaN();
  bad.publish(nan_pose);
  EXPECT_TRUE(wait_for_warning("position is not finite"));
  geometry_msgs::PoseStamped skewed = commanded;
  skewed.pose.orientation.w = 0.5;
  bad.publish(skewed);
  EXPECT_TRUE(wait_for_warning("has norm 0.5"));
  geometry_msgs::PoseStamped elsewhere = commanded;
  elsewhere.header.frame_id = "camera";
  bad.publish(elsewhere);
  EXPECT_TRUE(wait_for_warning("unknown frame 'camera'"));

  const int more_steps = 100;
  const std::int64_t t_ns = step(step_client, more_steps);

  // The same run in-process. tessera_sim takes a command at its next haptic tick, so the bag's pose,
  // first seen after step `steps_before_command`, arrived either before that step or between its two
  // haptic ticks: replay both and compare with the one that matches.
  const auto& q = commanded.pose.orientation;
  const auto& p = commanded.pose.position;
  const Eigen::Isometry3d T = tessera::world::validate_pose_command({p.x, p.y, p.z}, Eigen::Quaterniond(q.w, q.x, q.y, q.z),
                                                                    commanded.header.frame_id, "world");
  auto replay = [&](bool mid_step) {
    tessera::world::Simulation sim(tessera::scene::load_scene_file(scene_path), tessera::world::builtin_registry());
    sim.step(steps_before_command);
    if (mid_step) sim.advance_to_ns(sim.wrench_rate().next_tick_after(sim.now_ns()));
    sim.command_tool_pose(T);
    sim.advance_to_ns(t_ns);
    return sim.tool_wrench();
  };
  const auto at_step = replay(false), mid_step = replay(true);
  double measured_z;
  {
    std::lock_guard<std::mutex> l(inbox.mutex);
    measured_z = inbox.wrench.wrench.force.z;
  }
  const auto expected = std::abs(measured_z - at_step.force_N.z()) <= std::abs(measured_z - mid_step.force_N.z()) ? at_step : mid_step;
  ASSERT_GT(expected.num_contacts, 0) << "the probe should be pressed into the block";
  ASSERT_GT(expected.force_N.z(), 0.01) << "the block should push the probe up";

  std::lock_guard<std::mutex> l(inbox.mutex);
  const auto& f = inbox.wrench.wrench.force;
  const auto& tq = inbox.wrench.wrench.torque;
  EXPECT_EQ(inbox.wrench.header.frame_id, "probe");
  const double tol = 1e-12 * expected.force_N.norm();
  EXPECT_NEAR(f.x, expected.force_N.x(), tol);
  EXPECT_NEAR(f.y, expected.force_N.y(), tol);
  EXPECT_NEAR(f.z, expected.force_N.z(), tol);
  EXPECT_NEAR(tq.x, expected.torque_Nm.x(), 1e-12);
  EXPECT_NEAR(tq.y, expected.torque_Nm.y(), 1e-12);
  EXPECT_NEAR(tq.z, expected.torque_Nm.z(), 1e-12);
}


// The watchdog (~tool_command_timeout_s, 0.1 s by default): with no command for longer than that the
// tool is flagged stale; a fresh command clears the flag; a command that arrives 0.3 s late by the
// commander's own clock is dropped with a warning and the tool keeps its last pose.
bool stale_flag = false, stale_seen = false;
void on_stale(const std_msgs::Bool::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  stale_flag = m->data;
  stale_seen = true;
}
bool wait_for_stale(bool value) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(10.0);
  while (ros::WallTime::now() < deadline) {
    {
      std::lock_guard<std::mutex> l(inbox.mutex);
      if (stale_seen && stale_flag == value) return true;
    }
    ros::WallDuration(0.01).sleep();
  }
  return false;
}

TEST(TesseraSim, WatchdogFlagsSilenceAndDropsLateCommands) {
  ros::NodeHandle nh;
  ros::Subscriber ss = nh.subscribe("tessera/probe/command_stale", 10, on_stale);
  ros::Subscriber ps = nh.subscribe("tessera/probe/pose", 100, on_pose);
  ros::Subscriber ws = nh.subscribe("tessera/probe/wrench", 100, on_wrench);
  ros::Subscriber ls = nh.subscribe("/rosout", 100, on_log);
  ros::Publisher cmd = nh.advertise<geometry_msgs::PoseStamped>("tessera/probe/pose_cmd", 10);
  ros::ServiceClient step_client = nh.serviceClient<tessera::Step>("tessera_sim/step");
  ASSERT_TRUE(step_client.waitForExistence(ros::Duration(30.0)));
  while (cmd.getNumSubscribers() == 0 || ps.getNumPublishers() == 0 || ws.getNumPublishers() == 0)
    ros::WallDuration(0.01).sleep();
  const std::int64_t t_ns = step(step_client, 1);
  EXPECT_TRUE(wait_for_stale(true)) << "more than 0.1 s of simulated time without a command";
  geometry_msgs::PoseStamped fresh;
  fresh.header.frame_id = "world";
  fresh.header.stamp.fromNSec(static_cast<std::uint64_t>(t_ns) + 10'000'000'000ull);  // the commander's clock
  fresh.pose.position.x = 0.02;
  fresh.pose.position.y = 0.02;
  fresh.pose.position.z = 0.024;
  fresh.pose.orientation.w = 1.0;
  cmd.publish(fresh);
  bool moved = false;
  for (int i = 0; i < 500 && !moved; ++i) {
    step(step_client, 1);
    std::lock_guard<std::mutex> l(inbox.mutex);
    moved = std::fabs(inbox.pose.pose.position.z - 0.024) < 1e-12;
  }
  ASSERT_TRUE(moved) << "the fresh command never reached tessera_sim";
  EXPECT_TRUE(wait_for_stale(false));
  step(step_client, 100);  // 0.2 s of simulated time without a command
  EXPECT_TRUE(wait_for_stale(true));
  // A command stamped 1 ms after the fresh one but sent at least 0.3 s (wall, realtime_factor 1) later.
  ros::WallDuration(0.3).sleep();
  geometry_msgs::PoseStamped late = fresh;
  late.header.stamp.fromNSec(fresh.header.stamp.toNSec() + 1'000'000ull);
  late.pose.position.z = 0.025;
  cmd.publish(late);
  EXPECT_TRUE(wait_for_warning("stale: late by"));
  {
    std::lock_guard<std::mutex> l(inbox.mutex);
    inbox.wrench_stamps_ns.clear();
  }
  const std::int64_t t_end = step(step_client, 5);
  std::lock_guard<std::mutex> l(inbox.mutex);
  EXPECT_NEAR(inbox.pose.pose.position.z, 0.024, 1e-12);
  // The wrench is published at every haptic tick: 5 main steps of 2 ms give 10 wrenches 1 ms apart.
  ASSERT_EQ(inbox.wrench_stamps_ns.size(), 10u);
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(inbox.wrench_stamps_ns[i], t_end - static_cast<std::int64_t>(9 - i) * 1'000'000);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "sim_wrench_test");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int rc = RUN_ALL_TESTS();
  spinner.stop();
  return rc;
}
