// tessera_sim — the ROS adapter of tessera::world::Simulation. No physics here.
//
// Parameters (private):
//   ~scene          path of the scene file (required)
//   ~start_paused   start paused, waiting for ~unpause or ~step (default false)
//   ~realtime_factor  simulated seconds per wall second when running (default 1.0; 0 = as fast as possible)
//   ~duration_s     stop (and exit 0) after this much simulated time, 0 = run until shut down
//   ~output_dir     if set: wrench.csv (every wrench tick) and summary.yaml (at exit) are written there
//   ~tool_command_timeout_s  tool-command watchdog (default 0.1 s of simulated time, > 0), see below
//   ~fluid_threading  where fluid steps run: inline (default), lock_step (own thread, same results)
//                   or real_time (own thread, the main loop never waits for it); see simulation.hpp
//   ~tissue_threading where tissue steps run, the same three choices (default inline): with real_time
//                   the wrench ticks never wait for a tissue step, so they keep the wall-clock pace
//                   (1 kHz at ~realtime_factor 1) while the tissue hands over at the ticks it has
//                   finished (see simulation.hpp); meant for ~realtime_factor > 0
//   ~view_threading  where scope frames are rendered, the same three choices (default inline): with
//                   real_time the wrench ticks never wait for a frame; a frame is published at the
//                   first tick after it is done, and a frame tick that comes while one is in flight is
//                   skipped (counted in summary.yaml); see simulation.hpp
//                   A threading value other than these three is an error naming the parameter.
//   ~haptic_priority SCHED_FIFO priority (1-99) of the thread that runs the wrench ticks, 0 = time-shared
//                   (default); applied only with ~realtime_factor > 0, refused without CAP_SYS_NICE (logged)
// Topics: subscribes  tessera/<tool>/pose_cmd  (geometry_msgs/PoseStamped, frame = the scene's world frame)
//         publishes   tessera/<tool>/wrench    (geometry_msgs/WrenchStamped, in the tool frame, at every tick
//                                               of the contact's rate group: 1 kHz in the default scene)
//                     tessera/<tool>/pose      (geometry_msgs/PoseStamped, the tool pose the simulation uses)
//                     tessera/<tool>/command_stale (std_msgs/Bool, latched, on every change)
//                     /clock (rosgraph_msgs/Clock, simulated time), tf2 world_frame → <tool>
// Running, the node advances one wrench tick at a time (paced by ~realtime_factor) and publishes after
// each; between tissue steps the wrench comes from the contact re-evaluated at the tool's new pose
// (Simulation::wrench_rate). A pose command is taken at the next haptic tick. Watchdog
// (world::CommandWatchdog): a pose command later than ~tool_command_timeout_s (its stamp behind the
// commander's clock as seen through the least-delayed command, timed on the wall clock times
// ~realtime_factor, the pace of a commander slowed with the simulation) or stamped before the last
// accepted one is dropped with a warning; when no command has been accepted for ~tool_command_timeout_s
// of simulated time the tool holds its last pose, command_stale turns true and a warning is logged
// (again when commands resume). With ~realtime_factor 0 (as fast as possible) the watchdog is off. Surface nodes the
// tool passed over without contact (tunnelling) are logged as a warning (throttled).
// With a fluid component, at each fluid hand-over, stamped with the fluid time of the state:
//   publishes   tessera/fluid/cavity_pressure (sensor_msgs/FluidPressure, Pa gauge, not absolute)
//               tessera/fluid/valves          (std_msgs/Float64MultiArray [inflow_open, outflow_open, pump_Pa],
//                                              the commands that state was computed with)
//               tessera/fluid/particles       (sensor_msgs/PointCloud2 in the world frame: x, y, z and
//                                              blood, the blood concentration at each debris particle)
//               tessera/fluid/slice           (sensor_msgs/Image 32FC1: fluid speed [m/s] on the grid's
//                                              mid-plane normal to y; column = +x, row = +z, one cell a pixel)
//   subscribes  tessera/fluid/valve_cmd       (std_msgs/Float64MultiArray [inflow_open, outflow_open], each in [0, 1])
//               tessera/fluid/pump_cmd        (std_msgs/Float64, pump pressure in Pa, >= 0)
// With a renderer component (the scope's view of the tissue), at each new frame, stamped with the simulated
// time of the state it shows (its frame tick):
//   publishes   tessera/<tool>/image_raw     (sensor_msgs/Image rgb8)
//               tessera/<tool>/camera_info   (sensor_msgs/CameraInfo: K, plumb_bob D, R = I, P = [K | 0]),
//                                            frame = the tool frame (+z the optical axis, +x image right);
//               with ~output_dir, each frame is also written there as scope_NNNNN.png (on a writer
//               thread: compressing one takes 3-17 ms, which would delay the wrench ticks; a frame
//               waits only for the previous frame's file).
// Services: ~pause, ~unpause, ~reset (std_srvs/Empty), ~step (tessera/Step: N main steps, then paused)
// Bad pose messages (NaN, non-unit quaternion, unknown frame) are rejected with a warning (throttled per field);
// the last good command is kept.
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/FluidPressure.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_srvs/Empty.h>
#include <tessera/Step.h>
#include <tf2_ros/transform_broadcaster.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/render/renderer.hpp"
#include "tessera/sim/async_step.hpp"
#include "tessera/sim/thread_priority.hpp"
#include "tessera/world/command_watchdog.hpp"
#include "tessera/world/recorder.hpp"
#include "tessera/world/simulation.hpp"
#include "tessera/world/tool_command.hpp"

namespace {

using tessera::world::Simulation;

// ~<name>: inline (default), lock_step or real_time; anything else is an Error naming the parameter.
tessera::world::Threading threading_param(ros::NodeHandle& pnh, const std::string& name) {
  const std::string value = pnh.param(name, std::string("inline"));
  if (value == "inline") return tessera::world::Threading::kInline;
  if (value == "lock_step") return tessera::world::Threading::kLockStep;
  if (value == "real_time") return tessera::world::Threading::kRealTime;
  throw tessera::Error("'" + value + "' is not inline, lock_step or real_time", {"", 0, "~" + name, -1});
}

// A scope frame to write as a PNG file.
struct PngFile {
  std::filesystem::path file;
  int width_px = 0, height_px = 0;
  std::vector<std::uint8_t> rgb;
};

ros::Time to_ros(tessera::sim::TimeNs t_ns) {
  ros::Time t;
  t.fromNSec(static_cast<std::uint64_t>(t_ns));
  return t;
}

class SimNode {
 public:
  SimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh, std::unique_ptr<Simulation> sim)
      : sim_(std::move(sim)), watchdog_(pnh.param("tool_command_timeout_s", 0.1)) {
    paused_ = pnh.param("start_paused", false);
    realtime_factor_ = pnh.param("realtime_factor", 1.0);
    duration_s_ = pnh.param("duration_s", 0.0);
    const std::string output_dir = pnh.param("output_dir", std::string());
    if (!output_dir.empty()) recorder_ = std::make_unique<tessera::world::Recorder>(output_dir, *sim_);

    clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 10);
    if (sim_->has_tool()) {
      const std::string tool = sim_->tool().name;
      wrench_pub_ = nh.advertise<geometry_msgs::WrenchStamped>("tessera/" + tool + "/wrench", 100);
      pose_pub_ = nh.advertise<geometry_msgs::PoseStamped>("tessera/" + tool + "/pose", 100);
      pose_sub_ = nh.subscribe("tessera/" + tool + "/pose_cmd", 100, &SimNode::on_pose, this);
      stale_pub_ = nh.advertise<std_msgs::Bool>("tessera/" + tool + "/command_stale", 1, true);
    }
    haptic_priority_ = pnh.param("haptic_priority", 0);
    if (sim_->tissue()) sim_->set_tissue_threading(threading_param(pnh, "tissue_threading"));
    if (sim_->has_fluid()) {
      sim_->set_fluid_threading(threading_param(pnh, "fluid_threading"));
      pressure_pub_ = nh.advertise<sensor_msgs::FluidPressure>("tessera/fluid/cavity_pressure", 10);
      valves_pub_ = nh.advertise<std_msgs::Float64MultiArray>("tessera/fluid/valves", 10);
      particles_pub_ = nh.advertise<sensor_msgs::PointCloud2>("tessera/fluid/particles", 10);
      slice_pub_ = nh.advertise<sensor_msgs::Image>("tessera/fluid/slice", 10);
      valve_sub_ = nh.subscribe("tessera/fluid/valve_cmd", 10, &SimNode::on_valves, this);
      pump_sub_ = nh.subscribe("tessera/fluid/pump_cmd", 10, &SimNode::on_pump, this);
    }
    if (sim_->view_camera()) {
      sim_->set_view_threading(threading_param(pnh, "view_threading"));
      image_pub_ = nh.advertise<sensor_msgs::Image>("tessera/" + sim_->tool().name + "/image_raw", 2);
      info_pub_ = nh.advertise<sensor_msgs::CameraInfo>("tessera/" + sim_->tool().name + "/camera_info", 2);
      png_dir_ = output_dir;
      if (!png_dir_.empty())
        png_writer_ = std::make_unique<tessera::sim::AsyncStep<PngFile, std::filesystem::path>>([](const PngFile& png) {
          tessera::render::write_png(png.file, png.width_px, png.height_px, png.rgb);
          return png.file;
        });
    }
    services_.push_back(pnh.advertiseService("pause", &SimNode::on_pause, this));
    services_.push_back(pnh.advertiseService("unpause", &SimNode::on_unpause, this));
    services_.push_back(pnh.advertiseService("reset", &SimNode::on_reset, this));
    services_.push_back(pnh.advertiseService("step", &SimNode::on_step, this));
    publish();
  }

  // Paces wrench ticks against the wall clock until shutdown or ~duration_s.
  void run() {
    // Here, after the engine threads have started: a thread inherits its creator's policy, and the
    // engines must stay time-shared.
    if (haptic_priority_ > 0 && realtime_factor_ > 0) {
      const std::string refused = tessera::sim::request_realtime_priority(haptic_priority_);
      if (refused.empty())
        ROS_INFO("tessera_sim: wrench ticks run under SCHED_FIFO priority %d", haptic_priority_);
      else
        ROS_WARN("tessera_sim: ~haptic_priority %d not applied (%s); wrench ticks stay time-shared", haptic_priority_,
                 refused.c_str());
    }
    const tessera::sim::Rate tick = sim_->wrench_rate();
    auto next = std::chrono::steady_clock::now();
    while (ros::ok()) {
      if (paused_) {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        next = std::chrono::steady_clock::now();
        continue;
      }
      tessera::sim::TimeNs dt_ns;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const tessera::sim::TimeNs t0 = sim_->now_ns(), t1 = tick.next_tick_after(t0);
        advance_to(t1);
        dt_ns = t1 - t0;
      }
      if (duration_s_ > 0 && tessera::sim::ns_to_seconds(sim_->now_ns()) >= duration_s_ - 1e-12) break;
      if (realtime_factor_ > 0) {
        next += std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(dt_ns) / realtime_factor_));
        std::this_thread::sleep_until(next);
      }
    }
    finish_png();
    if (recorder_) recorder_->write_summary(accepted_, rejected_);
  }

 private:
  // Advances to t_end_ns one wrench tick at a time, recording and publishing after each; a failing
  // step is logged and pauses the simulation.
  void advance_to(tessera::sim::TimeNs t_end_ns) {
    const tessera::sim::Rate tick = sim_->wrench_rate();
    try {
      while (sim_->now_ns() < t_end_ns) {
        {
          std::lock_guard<std::mutex> command_lock(command_mutex_);
          if (pending_pose_) sim_->command_tool_pose(*pending_pose_);
          pending_pose_.reset();
        }
        sim_->advance_to_ns(std::min(tick.next_tick_after(sim_->now_ns()), t_end_ns));
        now_ns_ = sim_->now_ns();
        if (recorder_) recorder_->record(*sim_);
        publish();
      }
    } catch (const tessera::Error& e) {
      ROS_ERROR("tessera_sim: step failed, pausing: %s", e.what());
      paused_ = true;
      publish();
    }
  }
  // n main steps.
  void advance(int n) {
    const tessera::sim::Rate main = tessera::sim::Rate::from_Hz(sim_->scene().rate_Hz("main"));
    advance_to(main.tick_ns(main.ticks_before(sim_->now_ns()) + n));
  }

  void publish() {
    const ros::Time stamp = to_ros(sim_->now_ns());
    rosgraph_msgs::Clock clock;
    clock.clock = stamp;
    clock_pub_.publish(clock);
    if (sim_->view_frames() != last_view_frame_) publish_view();
    if (sim_->has_fluid() && sim_->fluid_outputs().time_s != last_fluid_time_s_) publish_fluid();
    if (!sim_->has_tool()) return;
    const auto w = sim_->tool_wrench();
    if (w.tunnelled_nodes > tunnelled_reported_) {
      tunnelled_reported_ = w.tunnelled_nodes;
      ROS_WARN_THROTTLE(1.0, "tessera_sim: the tool passed over %ld surface nodes without contact so far (tunnelling: "
                        "it moves more than half its radius per contact update)", w.tunnelled_nodes);
    }
    bool stale;
    {
      std::lock_guard<std::mutex> command_lock(command_mutex_);
      stale = realtime_factor_ > 0 && watchdog_.stale(sim_->now_ns());
    }
    if (stale != command_stale_ || !stale_published_) {
      if (stale_published_)
        ROS_WARN("tessera_sim: %s", stale ? "no tool command within ~tool_command_timeout_s: the tool holds its last pose"
                                          : "tool commands resumed");
      command_stale_ = stale;
      stale_published_ = true;
      std_msgs::Bool flag;
      flag.data = stale;
      stale_pub_.publish(flag);
    }
    geometry_msgs::WrenchStamped msg;
    msg.header.stamp = stamp;
    msg.header.frame_id = sim_->tool().name;
    msg.wrench.force.x = w.force_N.x();
    msg.wrench.force.y = w.force_N.y();
    msg.wrench.force.z = w.force_N.z();
    msg.wrench.torque.x = w.torque_Nm.x();
    msg.wrench.torque.y = w.torque_Nm.y();
    msg.wrench.torque.z = w.torque_Nm.z();
    wrench_pub_.publish(msg);

    const Eigen::Isometry3d& T = sim_->tool_state().T_world_tool;
    const Eigen::Quaterniond q(T.linear());
    geometry_msgs::TransformStamped tf;
    tf.header.stamp = stamp;
    tf.header.frame_id = sim_->scene().world_frame;
    tf.child_frame_id = sim_->tool().name;
    tf.transform.translation.x = T.translation().x();
    tf.transform.translation.y = T.translation().y();
    tf.transform.translation.z = T.translation().z();
    tf.transform.rotation.w = q.w();
    tf.transform.rotation.x = q.x();
    tf.transform.rotation.y = q.y();
    tf.transform.rotation.z = q.z();
    tf_.sendTransform(tf);
    geometry_msgs::PoseStamped pose;
    pose.header = tf.header;
    pose.pose.position.x = tf.transform.translation.x;
    pose.pose.position.y = tf.transform.translation.y;
    pose.pose.position.z = tf.transform.translation.z;
    pose.pose.orientation = tf.transform.rotation;
    pose_pub_.publish(pose);
  }

  void publish_fluid() {
    const tessera::world::FluidOutputs& f = sim_->fluid_outputs();
    last_fluid_time_s_ = f.time_s;
    std_msgs::Header header;
    header.stamp = to_ros(tessera::sim::seconds_to_ns(f.time_s));
    header.frame_id = sim_->scene().world_frame;
    sensor_msgs::FluidPressure pressure;
    pressure.header = header;
    pressure.fluid_pressure = f.hydraulics.cavity_pressure_Pa;
    pressure_pub_.publish(pressure);
    std_msgs::Float64MultiArray valves;
    valves.data = {f.commands.inflow_open, f.commands.outflow_open, f.commands.pump_pressure_Pa};
    valves_pub_.publish(valves);

    sensor_msgs::PointCloud2 cloud;
    cloud.header = header;
    sensor_msgs::PointCloud2Modifier modifier(cloud);
    modifier.setPointCloud2Fields(4, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32,
                                  "z", 1, sensor_msgs::PointField::FLOAT32, "blood", 1, sensor_msgs::PointField::FLOAT32);
    modifier.resize(static_cast<std::size_t>(f.particle_positions_m.cols()));
    sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), blood(cloud, "blood");
    for (Eigen::Index i = 0; i < f.particle_positions_m.cols(); ++i, ++x, ++blood) {
      for (int a = 0; a < 3; ++a) x[a] = static_cast<float>(f.particle_positions_m(a, i));
      *blood = static_cast<float>(f.particle_blood[i]);
    }
    particles_pub_.publish(cloud);

    sensor_msgs::Image slice;
    slice.header = header;
    slice.encoding = "32FC1";
    slice.width = static_cast<std::uint32_t>(f.slice.width);
    slice.height = static_cast<std::uint32_t>(f.slice.height);
    slice.is_bigendian = 0;
    slice.step = slice.width * sizeof(float);
    slice.data.resize(f.slice.values.size() * sizeof(float));
    if (!f.slice.values.empty()) std::memcpy(slice.data.data(), f.slice.values.data(), slice.data.size());
    slice_pub_.publish(slice);
  }

  // The scope's newest frame as Image + CameraInfo, and as a PNG in ~output_dir (a failed write is
  // logged once and turns the PNG output off; the simulation goes on).
  void publish_view() {
    last_view_frame_ = sim_->view_frames();
    const tessera::world::ViewFrame* view = sim_->view_frame();
    if (!view) return;
    const tessera::render::Frame* f = &view->frame;
    const tessera::render::CameraModel& c = *sim_->view_camera();
    std_msgs::Header header;
    header.stamp = to_ros(tessera::sim::seconds_to_ns(view->time_s));
    header.frame_id = sim_->tool().name;
    sensor_msgs::Image img;
    img.header = header;
    img.width = f->width_px, img.height = f->height_px;
    img.encoding = "rgb8", img.step = 3 * f->width_px;
    img.data = f->rgb;
    image_pub_.publish(img);
    sensor_msgs::CameraInfo info;
    info.header = header;
    info.width = c.width_px, info.height = c.height_px;
    info.distortion_model = "plumb_bob";
    info.D = {c.distortion.k1, c.distortion.k2, c.distortion.p1, c.distortion.p2, c.distortion.k3};
    info.K = {c.fx_px, 0, c.cx_px, 0, c.fy_px, c.cy_px, 0, 0, 1};
    info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    info.P = {c.fx_px, 0, c.cx_px, 0, 0, c.fy_px, c.cy_px, 0, 0, 0, 1, 0};
    info_pub_.publish(info);
    if (png_dir_.empty()) return;
    char name[32];
    std::snprintf(name, sizeof name, "scope_%05lld.png", static_cast<long long>(last_view_frame_));
    finish_png();
    if (!png_dir_.empty()) png_writer_->post(PngFile{std::filesystem::path(png_dir_) / name, f->width_px, f->height_px, f->rgb});
  }
  // Waits for the PNG file being written, if any.
  void finish_png() {
    if (!png_writer_ || !png_writer_->in_flight()) return;
    try {
      png_writer_->take();
    } catch (const tessera::Error& e) {
      ROS_ERROR("tessera_sim: %s; no more scope frames are written", e.what());
      png_dir_.clear();
    }
  }

  void on_pose(const geometry_msgs::PoseStamped::ConstPtr& msg) {
    const auto& p = msg->pose.position;
    const auto& o = msg->pose.orientation;
    try {
      const Eigen::Isometry3d T = tessera::world::validate_pose_command(
          {p.x, p.y, p.z}, Eigen::Quaterniond(o.w, o.x, o.y, o.z), msg->header.frame_id, sim_->scene().world_frame);
      // Handed to the stepping thread through pending_pose_ (taken at its next tick), so a command is
      // received, and timed by the watchdog, without waiting for a tissue step to finish.
      std::lock_guard<std::mutex> lock(command_mutex_);
      const double paced_s = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count() * realtime_factor_;
      const auto verdict = watchdog_.receive(static_cast<std::int64_t>(msg->header.stamp.toNSec()),
                                             static_cast<std::int64_t>(paced_s * 1e9), now_ns_.load());
      if (realtime_factor_ > 0 && verdict != tessera::world::CommandWatchdog::Verdict::kAccepted)
        throw tessera::Error(verdict == tessera::world::CommandWatchdog::Verdict::kLate
                                 ? "stale: late by " + std::to_string(watchdog_.last_lateness_s()) + " s (timeout ~tool_command_timeout_s)"
                                 : std::string("stale: stamped before the last accepted command"),
                             {"", 0, "header.stamp", -1});
      pending_pose_ = T;
      ++accepted_;
    } catch (const tessera::Error& e) {
      ++rejected_;
      warn_rejected("tool pose", e);
    }
  }

  void on_valves(const std_msgs::Float64MultiArray::ConstPtr& msg) {
    try {
      if (msg->data.size() != 2) throw tessera::Error("expected [inflow_open, outflow_open]", {"", 0, "data", -1});
      std::lock_guard<std::mutex> lock(mutex_);
      sim_->command_valves(msg->data[0], msg->data[1]);
    } catch (const tessera::Error& e) {
      warn_rejected("valve command", e);
    }
  }
  void on_pump(const std_msgs::Float64::ConstPtr& msg) {
    try {
      std::lock_guard<std::mutex> lock(mutex_);
      sim_->command_pump_pressure(msg->data);
    } catch (const tessera::Error& e) {
      warn_rejected("pump command", e);
    }
  }

  // Throttled per offending field, so one kind of bad input cannot hide another.
  void warn_rejected(const std::string& what, const tessera::Error& e) {
    const ros::WallTime now = ros::WallTime::now();
    ros::WallTime& last = last_warning_[what + e.context().field];
    if (last.isZero() || (now - last).toSec() >= 1.0) {
      last = now;
      ROS_WARN("tessera_sim: rejected %s (keeping the last good one): %s", what.c_str(), e.what());
    }
  }

  bool on_pause(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
    paused_ = true;
    return true;
  }
  bool on_unpause(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
    paused_ = false;
    return true;
  }
  bool on_reset(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
    std::lock_guard<std::mutex> lock(mutex_);
    sim_->reset();
    {
      std::lock_guard<std::mutex> command_lock(command_mutex_);
      watchdog_.reset();
      pending_pose_.reset();
    }
    now_ns_ = sim_->now_ns();
    publish();
    return true;
  }
  bool on_step(tessera::Step::Request& req, tessera::Step::Response& res) {
    paused_ = true;
    std::lock_guard<std::mutex> lock(mutex_);
    advance(static_cast<int>(req.steps));
    res.success = true;
    res.sim_time_ns = sim_->now_ns();
    return true;
  }

  std::unique_ptr<Simulation> sim_;
  std::unique_ptr<tessera::world::Recorder> recorder_;
  std::mutex command_mutex_;  // guards watchdog_, pending_pose_ and the command counts
  tessera::world::CommandWatchdog watchdog_;
  std::optional<Eigen::Isometry3d> pending_pose_;
  std::atomic<tessera::sim::TimeNs> now_ns_{0};
  bool command_stale_ = false, stale_published_ = false;
  long tunnelled_reported_ = 0;
  ros::Publisher image_pub_, info_pub_;  // the renderer component's frames
  std::string png_dir_;                  // where they are written, empty = not written
  std::unique_ptr<tessera::sim::AsyncStep<PngFile, std::filesystem::path>> png_writer_;  // with png_dir_
  std::int64_t last_view_frame_ = 0;
  std::mutex mutex_;
  std::atomic<bool> paused_{false};
  double realtime_factor_ = 1.0;
  double duration_s_ = 0.0;
  int haptic_priority_ = 0;
  long accepted_ = 0, rejected_ = 0;
  std::map<std::string, ros::WallTime> last_warning_;
  ros::Publisher clock_pub_, wrench_pub_, pose_pub_, stale_pub_, pressure_pub_, valves_pub_, particles_pub_, slice_pub_;
  ros::Subscriber pose_sub_, valve_sub_, pump_sub_;
  double last_fluid_time_s_ = -1.0;
  std::vector<ros::ServiceServer> services_;
  tf2_ros::TransformBroadcaster tf_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "tessera_sim");
  ros::NodeHandle nh, pnh("~");
  std::string scene_path;
  if (!pnh.getParam("scene", scene_path)) {
    ROS_FATAL("tessera_sim: the private parameter ~scene (path of a scene file) is required");
    return 1;
  }
  std::unique_ptr<Simulation> sim;
  try {
    sim = std::make_unique<Simulation>(tessera::scene::load_scene_file(scene_path), tessera::world::builtin_registry());
  } catch (const tessera::Error& e) {
    ROS_FATAL("tessera_sim: %s", e.what());
    return 1;
  }
  std::unique_ptr<SimNode> node;
  try {
    node = std::make_unique<SimNode>(nh, pnh, std::move(sim));
  } catch (const tessera::Error& e) {  // a bad parameter (e.g. ~tool_command_timeout_s <= 0)
    ROS_FATAL("tessera_sim: %s", e.what());
    return 1;
  }
  ros::AsyncSpinner spinner(2);
  spinner.start();
  node->run();
  spinner.stop();
  return 0;
}
