// rostest: endoscope_camera renders commanded instrument poses, tool_tracker finds the tip in its
// images; the tracked tip is within 1 mm of the rendered ground truth (noise-free renders), the ground
// truth is the commanded tip, the temporal filter settles within 1 mm too, a tip outside the view
// gives "not found" and no pose, and bad images (wrong encoding, empty, wrong size) and bad pose
// commands are dropped with a warning while both nodes keep working.
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/String.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "tessera/render/laparoscopy.hpp"

namespace {

using tessera::render::TrocarState;

struct Inbox {
  std::mutex mutex;
  std::map<ros::Time, Eigen::Vector3d> truth, tracked, filtered;  // by image stamp
  std::vector<std::string> statuses;
  std::map<std::string, std::vector<std::string>> warnings;  // by node
};
Inbox inbox;

Eigen::Vector3d position(const geometry_msgs::PoseStamped& m) {
  return {m.pose.position.x, m.pose.position.y, m.pose.position.z};
}
void on_truth(const geometry_msgs::PoseStamped::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.truth[m->header.stamp] = position(*m);
}
void on_tracked(const geometry_msgs::PoseStamped::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.tracked[m->header.stamp] = position(*m);
}
void on_filtered(const geometry_msgs::PoseStamped::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.filtered[m->header.stamp] = position(*m);
}
void on_status(const std_msgs::String::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.statuses.push_back(m->data);
}
void on_log(const rosgraph_msgs::Log::ConstPtr& m) {
  if (m->level != rosgraph_msgs::Log::WARN) return;
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.warnings[m->name].push_back(m->msg);
}

geometry_msgs::PoseStamped command(const Eigen::Isometry3d& T) {
  geometry_msgs::PoseStamped m;
  m.header.frame_id = "world";
  m.header.stamp = ros::Time::now();
  const Eigen::Quaterniond q(T.linear());
  m.pose.position.x = T.translation().x(), m.pose.position.y = T.translation().y();
  m.pose.position.z = T.translation().z();
  m.pose.orientation.w = q.w(), m.pose.orientation.x = q.x(), m.pose.orientation.y = q.y(), m.pose.orientation.z = q.z();
  return m;
}

// Waits (wall time) until pred() holds under the inbox lock.
template <class Pred>
bool wait_for(Pred pred, double timeout_s = 15.0) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::WallTime::now() < deadline) {
    {
      std::lock_guard<std::mutex> l(inbox.mutex);
      if (pred()) return true;
    }
    ros::WallDuration(0.01).sleep();
  }
  return false;
}

// After commanding tip_camera_m: the stamp of the first rendered frame whose ground truth is that tip.
ros::Time frame_showing(const Eigen::Vector3d& tip_camera_m) {
  ros::Time stamp;
  wait_for([&] {
    for (const auto& [t, p] : inbox.truth)
      if ((p - tip_camera_m).norm() < 1e-9) return stamp = t, true;
    return false;
  });
  return stamp;
}

// After commanding tip_camera_m: the stamp of a tracked frame whose ground truth is that tip (the
// tracker may skip frames: it keeps only the newest image).
ros::Time tracked_frame_showing(const Eigen::Vector3d& tip_camera_m) {
  ros::Time stamp;
  wait_for([&] {
    for (const auto& [t, p] : inbox.tracked) {
      const auto it = inbox.truth.find(t);
      if (it != inbox.truth.end() && (it->second - tip_camera_m).norm() < 1e-9) return stamp = t, true;
    }
    return false;
  });
  return stamp;
}

class ToolTracking : public ::testing::Test {
 protected:
  void SetUp() override {
    cmd_ = nh_.advertise<geometry_msgs::PoseStamped>("tessera/instrument/pose_cmd", 10);
    image_ = nh_.advertise<sensor_msgs::Image>("laparoscope/image_raw", 10);
    subs_.push_back(nh_.subscribe("laparoscope/tool_tip_ground_truth", 100, on_truth));
    subs_.push_back(nh_.subscribe("tool/pose", 100, on_tracked));
    subs_.push_back(nh_.subscribe("tool/pose_filtered", 100, on_filtered));
    subs_.push_back(nh_.subscribe("tool/status", 100, on_status));
    subs_.push_back(nh_.subscribe("/rosout", 100, on_log));
    ASSERT_TRUE(wait_for([&] { return cmd_.getNumSubscribers() > 0 && image_.getNumSubscribers() > 0; }));
    // The tracker is up once it has tracked a frame.
    ASSERT_TRUE(wait_for([] { return !inbox.tracked.empty(); }, 30.0)) << "tool_tracker published no pose";
    // This test's new /rosout subscription must be connected to the camera's, the tracker's and this
    // node's own log publishers before it provokes warnings, or they are lost (seen in a fresh root).
    ASSERT_TRUE(wait_for([&] { return subs_.back().getNumPublishers() >= 3; })) << "/rosout publishers not connected";
  }
  const tessera::render::LapSceneSpec spec_ = tessera::render::default_lap_scene(0.005);
  ros::NodeHandle nh_;
  ros::Publisher cmd_, image_;
  std::vector<ros::Subscriber> subs_;
  ros::AsyncSpinner spinner_{1};
  void TearDown() override {}

 public:
  ToolTracking() { spinner_.start(); }
};

TEST_F(ToolTracking, TracksRenderedPosesWithinOneMillimetre) {
  // The tip resting on the tissue board (as the seed's protocol) at five board points (m, in the
  // board plane) with different rolls; the instrument through the trocar.
  const Eigen::Vector2d points[] = {{0.0, 0.0}, {-0.03, 0.02}, {0.025, -0.02}, {-0.01, -0.025}, {0.02, 0.025}};
  Eigen::Vector3d n = spec_.board_normal.normalized();
  if (n.dot(spec_.T_world_trocar.translation() - spec_.board_centre_m) < 0) n = -n;
  const Eigen::Vector3d e1 = Eigen::Vector3d::UnitX(), e2 = n.cross(e1);
  int k = 0;
  for (const Eigen::Vector2d& xy : points) {
    const Eigen::Vector3d on_board = spec_.board_centre_m + xy.x() * e1 + xy.y() * e2;
    const Eigen::Vector3d tip_world = on_board + 0.5 * spec_.instrument.diameter_m * n;  // the cap rests on it
    const TrocarState s = tessera::render::trocar_state_for_tip(spec_.T_world_trocar, tip_world, 0.7 * k++);
    const Eigen::Isometry3d T = tessera::render::tool_pose(spec_.T_world_trocar, s);
    cmd_.publish(command(T));
    const Eigen::Vector3d tip = spec_.T_world_camera.inverse() * T.translation();
    ASSERT_FALSE(frame_showing(tip).isZero()) << "no frame rendered the commanded tip " << tip.transpose();
    const ros::Time stamp = tracked_frame_showing(tip);
    {
      std::lock_guard<std::mutex> l(inbox.mutex);
      ASSERT_FALSE(stamp.isZero()) << "no frame of tip " << tip.transpose() << " tracked; last status: "
                                   << (inbox.statuses.empty() ? "none" : inbox.statuses.back());
      const double error_m = (inbox.tracked[stamp] - tip).norm();
      std::printf("board point (%.3f, %.3f): tracked tip error %.3f mm\n", xy.x(), xy.y(), 1e3 * error_m);
      EXPECT_LT(error_m, 1e-3) << "board point " << xy.transpose();
    }
    // The temporal filter follows the jump to this pose (restart after max_rejections frames) and
    // settles on it: its third frame showing the pose is within 1 mm too.
    std::vector<ros::Time> settled;
    ASSERT_TRUE(wait_for([&] {
      settled.clear();
      for (const auto& [t, p] : inbox.filtered) {
        const auto it = inbox.truth.find(t);
        if (it != inbox.truth.end() && (it->second - tip).norm() < 1e-9) settled.push_back(t);
      }
      return settled.size() >= 3;
    })) << "tool/pose_filtered did not settle on the pose";
    std::lock_guard<std::mutex> l(inbox.mutex);
    EXPECT_LT((inbox.filtered[settled[2]] - tip).norm(), 1e-3) << "filtered, board point " << xy.transpose();
  }
}

TEST_F(ToolTracking, TipOutOfViewIsNotFound) {
  // The tip 80 mm above the optical axis at 100 mm depth: above the top of the image.
  const Eigen::Isometry3d T = tessera::render::tool_pose(
      spec_.T_world_trocar, tessera::render::trocar_state_for_tip(spec_.T_world_trocar, spec_.T_world_camera * Eigen::Vector3d(0, -0.08, 0.1)));
  ASSERT_TRUE(spec_.camera.project(spec_.T_world_camera.inverse() * T.translation()).y() < 0);
  {
    std::lock_guard<std::mutex> l(inbox.mutex);
    inbox.statuses.clear();
  }
  cmd_.publish(command(T));
  const ros::Time stamp = frame_showing(spec_.T_world_camera.inverse() * T.translation());
  ASSERT_FALSE(stamp.isZero());
  // Two further frames: their status says why there is no pose, and no pose came for the stamp.
  ASSERT_TRUE(wait_for([&] {
    return inbox.statuses.size() >= 3 && inbox.statuses.back() != "found";
  }));
  ros::WallDuration(0.3).sleep();
  std::lock_guard<std::mutex> l(inbox.mutex);
  EXPECT_EQ(inbox.tracked.count(stamp), 0u);
}

TEST_F(ToolTracking, BadImagesAndCommandsAreDroppedAndBothNodesGoOn) {
  sensor_msgs::Image good;
  good.header.frame_id = "laparoscope_optical";
  good.width = spec_.camera.width_px, good.height = spec_.camera.height_px;
  good.encoding = "rgb8", good.step = 3 * good.width;
  good.data.assign(good.step * good.height, 128);
  sensor_msgs::Image wrong_encoding = good, empty = good, small = good;
  wrong_encoding.encoding = "32FC1";
  empty.data.clear();
  small.width = 320, small.height = 240, small.step = 960;
  small.data.assign(960 * 240, 128);
  int n = 0;
  for (sensor_msgs::Image* m : {&wrong_encoding, &empty, &small}) {
    m->header.stamp = ros::Time(1000 + n++, 0);
    image_.publish(*m);
    ros::WallDuration(0.05).sleep();
  }
  ASSERT_TRUE(wait_for([] {
    const auto& w = inbox.warnings["/tool_tracker"];
    auto has = [&](const char* s) {
      for (const std::string& m : w)
        if (m.find(s) != std::string::npos) return true;
      return false;
    };
    return has("image.encoding") && has("image.data") && has("image.size");
  })) << "tool_tracker did not warn about each bad image";
  // A NaN command and one through the trocar point are rejected; the previous pose stays.
  const Eigen::Isometry3d T = tessera::render::tool_pose(spec_.T_world_trocar, {0.02, -0.03, 0.1, 0.0});
  cmd_.publish(command(T));
  const Eigen::Vector3d tip = spec_.T_world_camera.inverse() * T.translation();
  ASSERT_FALSE(frame_showing(tip).isZero());
  geometry_msgs::PoseStamped nan = command(T), at_pivot = command(spec_.T_world_trocar);
  nan.pose.position.x = std::numeric_limits<double>::quiet_NaN();
  cmd_.publish(nan);
  cmd_.publish(at_pivot);
  ASSERT_TRUE(wait_for([] { return inbox.warnings["/endoscope_camera"].size() >= 2; }));
  // Both nodes go on: a later frame still shows the last good pose and is tracked within 1 mm.
  ros::Time after;
  {
    std::lock_guard<std::mutex> l(inbox.mutex);
    after = inbox.truth.rbegin()->first;
  }
  ros::Time stamp;
  ASSERT_TRUE(wait_for([&] {
    for (auto it = inbox.tracked.upper_bound(after); it != inbox.tracked.end(); ++it)
      return stamp = it->first, true;
    return false;
  }));
  std::lock_guard<std::mutex> l(inbox.mutex);
  EXPECT_LT((inbox.truth[stamp] - tip).norm(), 1e-9);
  EXPECT_LT((inbox.tracked[stamp] - tip).norm(), 1e-3);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(inbox.tracked.count(ros::Time(1000 + i, 0)), 0u);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "tool_tracking_rostest");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
