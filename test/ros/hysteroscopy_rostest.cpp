// rostest: tessera_sim on the hysteroscopy scene, through ROS only. With the outflow shut the
// published cavity pressure follows the lumped compliance model's exact filling curve
// P(t) = P_pump + (P(t_c) − P_pump) e^(−(t − t_c)/τ), τ = C_cav R_in (spec §3.5; the hydraulics
// integrate it exactly, so the samples sit on it to rounding); with both valves shut the pressure,
// hence the distension volume V_rest + C P, holds; bad valve and pump commands (NaN, out of range,
// wrong size) are rejected with a warning and the node goes on stepping with the last good ones.
// Particles and the speed slice are published at each hand-over with the grid's shape. The scope's
// frames, rendered on the view thread in lock-step, arrive at every render tick (5 Hz), stamped with
// the tick whose state they show, with a CameraInfo of the same stamp and the scene's image size.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/FluidPressure.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_msgs/Float64.h>
#include <std_msgs/Float64MultiArray.h>
#include <tessera/Step.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "tessera/fluid/factory.hpp"
#include "tessera/scene/scene_file.hpp"

namespace {

// One fluid hand-over as seen through ROS: the stamped pressure and the commands that state used
// (the valves message the node publishes right after it, which carries no stamp).
struct HandOver {
  double pressure_Pa = 0.0;
  std::vector<double> valves;
};

// Pressure and valves arrive on two connections with no order between them (a valves message can
// be handled before the pressure published just ahead of it), so each topic is kept in its own
// arrival order; roscpp calls one subscription's callbacks in order. The i-th valves message then
// belongs to the i-th pressure: both topics are subscribed after the node's first publish and the
// test waits for each hand-over before stepping on (see step_fluid_period).
struct Inbox {
  std::mutex mutex;
  std::vector<std::pair<std::int64_t, double>> pressures;  // (stamp [ns], cavity pressure [Pa])
  std::vector<std::vector<double>> valves;
  sensor_msgs::PointCloud2 cloud;
  sensor_msgs::Image slice;
  std::vector<sensor_msgs::Image> frames;   // the scope's images (the rgb of the last only)
  std::vector<std::int64_t> info_stamps_ns;
  std::vector<std::string> warnings;
};

Inbox inbox;

void on_pressure(const sensor_msgs::FluidPressure::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.pressures.emplace_back(static_cast<std::int64_t>(m->header.stamp.toNSec()), m->fluid_pressure);
}
void on_valves(const std_msgs::Float64MultiArray::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.valves.push_back(m->data);
}
void on_cloud(const sensor_msgs::PointCloud2::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.cloud = *m;
}
void on_slice(const sensor_msgs::Image::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.slice = *m;
}
void on_frame(const sensor_msgs::Image::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  if (!inbox.frames.empty()) inbox.frames.back().data.clear();
  inbox.frames.push_back(*m);
}
void on_info(const sensor_msgs::CameraInfo::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.info_stamps_ns.push_back(static_cast<std::int64_t>(m->header.stamp.toNSec()));
}
void on_log(const rosgraph_msgs::Log::ConstPtr& m) {
  if (m->name != "/tessera_sim" || m->level != rosgraph_msgs::Log::WARN) return;
  std::lock_guard<std::mutex> l(inbox.mutex);
  inbox.warnings.push_back(m->msg);
}

// A hand-over is published before the step service answers, so waiting for it is waiting for
// delivery (milliseconds); 10 s leaves a loaded 2-core machine plenty of room.
bool wait_for(const std::function<bool()>& done, double timeout_s = 10.0) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::WallTime::now() < deadline) {
    {
      std::lock_guard<std::mutex> l(inbox.mutex);
      if (done()) return true;
    }
    ros::WallDuration(0.005).sleep();
  }
  return false;
}

int count_warnings(const std::string& needle) {
  int n = 0;
  for (const auto& w : inbox.warnings) n += w.find(needle) != std::string::npos;
  return n;
}

constexpr std::int64_t kFluidPeriodNs = 40'000'000;  // the scene's fluid rate, 25 Hz
constexpr int kMainPerFluid = 4;                      // main 100 Hz

// The hand-overs received so far, by stamp; filled only by step_fluid_period (test thread).
std::map<std::int64_t, HandOver> handovers;
std::vector<std::int64_t> stepped_stamps_ns;  // the hand-over each step_fluid_period call made, in order

// One fluid period of main steps; returns once its hand-over (stamped at the previous fluid tick)
// and the valves message after it have arrived. Each call after the first period from t = 0 makes
// exactly one hand-over, so after the k-th call both topics must hold exactly k messages, the
// pressures with the stamps stepped, in order; a lost or extra message fails here instead of
// pairing a valves message with the wrong state.
std::int64_t step_fluid_period(ros::ServiceClient& client) {
  tessera::Step srv;
  srv.request.steps = kMainPerFluid;
  EXPECT_TRUE(client.call(srv));
  const std::int64_t stamp = srv.response.sim_time_ns - kFluidPeriodNs;
  stepped_stamps_ns.push_back(stamp);
  const std::size_t n = stepped_stamps_ns.size();
  EXPECT_TRUE(wait_for([&] { return inbox.pressures.size() >= n && inbox.valves.size() >= n; }))
      << "no fluid hand-over published for t = " << stamp << " ns";
  std::lock_guard<std::mutex> l(inbox.mutex);
  EXPECT_EQ(inbox.pressures.size(), n);
  EXPECT_EQ(inbox.valves.size(), n);
  for (std::size_t i = 0; i < std::min(n, inbox.pressures.size()); ++i)
    EXPECT_EQ(inbox.pressures[i].first, stepped_stamps_ns[i]) << "hand-over " << i;
  if (inbox.pressures.size() == n && inbox.valves.size() == n && inbox.pressures.back().first == stamp)
    handovers[stamp] = {inbox.pressures.back().second, inbox.valves.back()};
  return stamp;
}

TEST(Hysteroscopy, CavityPressureFollowsTheComplianceModelAndBadCommandsAreRejected) {
  ros::NodeHandle nh, pnh("~");
  std::string scene_path;
  ASSERT_TRUE(pnh.getParam("scene", scene_path));
  const tessera::scene::SceneFile scene = tessera::scene::load_scene_file(scene_path);
  const tessera::fluid::StableFluidsModel model = tessera::fluid::read_stable_fluids_model(scene.find("fluid")->params);
  const double tau_s = model.hydraulics.compliance_m3_Pa * model.hydraulics.inflow_resistance_Pa_s_m3;
  const double pump_Pa = 13332.0;

  ros::Publisher valves = nh.advertise<std_msgs::Float64MultiArray>("tessera/fluid/valve_cmd", 10);
  ros::Publisher pump = nh.advertise<std_msgs::Float64>("tessera/fluid/pump_cmd", 10);
  ros::ServiceClient step = nh.serviceClient<tessera::Step>("tessera_sim/step");
  ASSERT_TRUE(step.waitForExistence(ros::Duration(60.0)));
  // The first period from t = 0 hands nothing over. The node publishes its initial state (t = 0)
  // before it serves ~step, so subscribing after this call keeps that message, which may reach one
  // topic's connection and not the other's, out of both.
  {
    tessera::Step srv;
    srv.request.steps = kMainPerFluid;
    ASSERT_TRUE(step.call(srv));
    ASSERT_EQ(srv.response.sim_time_ns, kFluidPeriodNs);
  }
  ros::Subscriber subs[] = {nh.subscribe("tessera/fluid/cavity_pressure", 100, on_pressure),
                            nh.subscribe("tessera/fluid/valves", 100, on_valves),
                            nh.subscribe("tessera/fluid/particles", 10, on_cloud),
                            nh.subscribe("tessera/fluid/slice", 10, on_slice),
                            nh.subscribe("tessera/" + scene.find("tool")->params.text("frame_id") + "/image_raw", 50, on_frame),
                            nh.subscribe("tessera/" + scene.find("tool")->params.text("frame_id") + "/camera_info", 50, on_info),
                            nh.subscribe("/rosout", 100, on_log)};
  const ros::WallTime connect_deadline = ros::WallTime::now() + ros::WallDuration(30.0);
  auto connected = [&] {
    for (const auto& s : subs)
      if (s.getNumPublishers() == 0) return false;
    return valves.getNumSubscribers() > 0 && pump.getNumSubscribers() > 0;
  };
  while (!connected() && ros::WallTime::now() < connect_deadline) ros::WallDuration(0.01).sleep();
  ASSERT_TRUE(connected());

  auto send_valves = [&](std::vector<double> v) {
    std_msgs::Float64MultiArray m;
    m.data = std::move(v);
    valves.publish(m);
  };
  auto send_pump = [&](double p) {
    std_msgs::Float64 m;
    m.data = p;
    pump.publish(m);
  };

  // --- Filling: outflow shut, pump at 100 mmHg. The command takes effect at the first fluid tick
  // after it arrives; the valves published with each state say which tick that was.
  send_valves({1.0, 0.0});
  send_pump(pump_Pa);
  std::vector<std::int64_t> stamps;
  for (int k = 0; k < 40; ++k) stamps.push_back(step_fluid_period(step));
  ASSERT_EQ(handovers.size(), stamps.size()) << "some fluid hand-overs were not received whole";
  std::int64_t t_c_ns = -1;  // start of the first step that ran with the outflow shut
  for (const std::int64_t s : stamps) {
    const HandOver& h = handovers.at(s);
    if (t_c_ns < 0 && h.valves == std::vector<double>{1.0, 0.0, pump_Pa}) t_c_ns = s - kFluidPeriodNs;
  }
  ASSERT_GE(t_c_ns, 0) << "the valve command never reached the fluid";
  ASSERT_LE(t_c_ns, 8 * kFluidPeriodNs) << "the valve command took more than 8 fluid periods to arrive";
  const double p_c = t_c_ns == 0 ? model.initial_cavity_pressure_Pa : handovers.at(t_c_ns).pressure_Pa;
  int checked = 0;
  for (const std::int64_t s : stamps) {
    if (s <= t_c_ns) continue;
    const double t = 1e-9 * static_cast<double>(s - t_c_ns);
    const double expected = pump_Pa + (p_c - pump_Pa) * std::exp(-t / tau_s);
    EXPECT_NEAR(handovers.at(s).pressure_Pa, expected, 1e-9 * pump_Pa) << "t - t_c = " << t << " s";
    ++checked;
  }
  EXPECT_GE(checked, 30);
  // The time constant read back from two samples 1.2 s apart.
  const double p1 = handovers.at(t_c_ns + kFluidPeriodNs).pressure_Pa;
  const double p2 = handovers.at(t_c_ns + 31 * kFluidPeriodNs).pressure_Pa;
  EXPECT_NEAR(1.2 / std::log((pump_Pa - p1) / (pump_Pa - p2)), tau_s, 1e-6 * tau_s);
  EXPECT_GT(p2, 0.6 * pump_Pa);

  // Particles (x, y, z, blood) inside the fluid box and the mid-plane speed slice of the grid.
  std::unique_lock<std::mutex> lock(inbox.mutex);
  const auto& g = model.grid;
  EXPECT_EQ(inbox.cloud.header.frame_id, scene.world_frame);
  ASSERT_GT(inbox.cloud.width, 0u);
  ASSERT_EQ(inbox.cloud.fields.size(), 4u);
  EXPECT_EQ(inbox.cloud.fields[3].name, "blood");
  sensor_msgs::PointCloud2ConstIterator<float> x(inbox.cloud, "x"), blood(inbox.cloud, "blood");
  for (std::uint32_t i = 0; i < inbox.cloud.width; ++i, ++x, ++blood)
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(x[a], g.origin_m[a]);
      EXPECT_LE(x[a], g.origin_m[a] + g.spacing_m * g.cells[a]);
      EXPECT_TRUE(std::isfinite(*blood));
    }
  EXPECT_EQ(inbox.slice.encoding, "32FC1");
  EXPECT_EQ(static_cast<int>(inbox.slice.width), g.nx());
  EXPECT_EQ(static_cast<int>(inbox.slice.height), g.nz());
  std::vector<float> speed(inbox.slice.width * inbox.slice.height);
  ASSERT_EQ(inbox.slice.data.size(), speed.size() * sizeof(float));
  std::memcpy(speed.data(), inbox.slice.data.data(), inbox.slice.data.size());
  float max_speed = 0.0f;
  for (float v : speed) {
    EXPECT_TRUE(std::isfinite(v) && v >= 0.0f);
    max_speed = std::max(max_speed, v);
  }
  EXPECT_GT(max_speed, 1e-4f) << "the inflow jet should move the fluid";

  lock.unlock();

  // Scope frames: one per render tick stepped (t = 0.2 .. 1.6 s; the t = 0 frame came before the
  // subscription), stamped with their tick, each with its CameraInfo, and not blank.
  constexpr std::int64_t kRenderPeriodNs = 200'000'000;
  const std::size_t frames = static_cast<std::size_t>((stamps.back() + kFluidPeriodNs) / kRenderPeriodNs);
  EXPECT_TRUE(wait_for([&] { return inbox.frames.size() >= frames && inbox.info_stamps_ns.size() >= frames; }));
  lock.lock();
  ASSERT_EQ(inbox.frames.size(), frames);
  ASSERT_EQ(inbox.info_stamps_ns.size(), frames);
  for (std::size_t i = 0; i < frames; ++i) {
    const sensor_msgs::Image& f = inbox.frames[i];
    EXPECT_EQ(static_cast<std::int64_t>(f.header.stamp.toNSec()), static_cast<std::int64_t>(i + 1) * kRenderPeriodNs);
    EXPECT_EQ(inbox.info_stamps_ns[i], static_cast<std::int64_t>(f.header.stamp.toNSec()));
    EXPECT_EQ(f.header.frame_id, scene.find("tool")->params.text("frame_id"));
    EXPECT_EQ(f.encoding, "rgb8");
    EXPECT_EQ(f.width, 320u);
    EXPECT_EQ(f.height, 240u);
  }
  const std::vector<std::uint8_t>& rgb = inbox.frames.back().data;
  ASSERT_EQ(rgb.size(), 3u * 320u * 240u);
  const auto [darkest, brightest] = std::minmax_element(rgb.begin(), rgb.end());
  EXPECT_GT(*brightest - *darkest, 50) << "the last scope frame is blank";
  lock.unlock();

  // --- Both valves shut: the pressure (and the distension volume) holds.
  send_valves({0.0, 0.0});
  std::vector<std::int64_t> held;
  for (int k = 0; k < 8; ++k) held.push_back(step_fluid_period(step));
  std::vector<double> closed;
  for (const std::int64_t s : held)
    if (handovers.at(s).valves == std::vector<double>{0.0, 0.0, pump_Pa}) closed.push_back(handovers.at(s).pressure_Pa);
  ASSERT_GE(closed.size(), 4u) << "the closing command did not reach the fluid within 4 fluid periods";
  for (double p : closed) EXPECT_NEAR(p, closed.front(), 1e-12 * pump_Pa);
  EXPECT_GT(closed.front(), p2);

  // --- Bad commands: each is rejected with a warning naming the field, the last good one is kept.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  send_valves({nan, 1.0});
  send_valves({0.0, 1.5});
  send_valves({1.0});
  send_pump(nan);
  EXPECT_TRUE(wait_for([] { return count_warnings("inflow_open") >= 1 && count_warnings("outflow_open") >= 1 &&
                                   count_warnings("expected [inflow_open, outflow_open]") >= 1 &&
                                   count_warnings("pump_pressure_Pa") >= 1; }));
  ros::WallDuration(1.1).sleep();  // past the per-field warning throttle
  send_pump(-5.0);
  EXPECT_TRUE(wait_for([] { return count_warnings("pump_pressure_Pa") >= 2; }));
  const std::int64_t after = [&] {
    std::int64_t s = 0;
    for (int k = 0; k < 2; ++k) s = step_fluid_period(step);
    return s;
  }();
  EXPECT_EQ(handovers.at(after).valves, (std::vector<double>{0.0, 0.0, pump_Pa}));
  EXPECT_NEAR(handovers.at(after).pressure_Pa, closed.front(), 1e-12 * pump_Pa);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "hysteroscopy_test");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int rc = RUN_ALL_TESTS();
  spinner.stop();
  return rc;
}
