// tool_tracker — the ROS adapter of vision::Tracker: locates a laparoscopic instrument's tip in 3D in
// each endoscope frame. No vision here: segmentation and the estimators are the core library's.
//
// Parameters (private):
//   ~tool_diameter_m   physical shaft diameter (default 0.005)
//   ~temporal_filter   also run vision::TipFilter over the frames, by image stamp (default false)
// Topics: subscribes  laparoscope/image_raw        (sensor_msgs/Image; rgb8, bgr8, rgba8 or bgra8, via cv_bridge)
//                     laparoscope/camera_info      (sensor_msgs/CameraInfo; plumb_bob or no distortion)
//                     laparoscope/trocar_position  (geometry_msgs/PointStamped, the trocar in the camera frame)
//         publishes   tool/pose        (geometry_msgs/PoseStamped: fused tip, z axis = shaft axis towards
//                                       the tip; roll is unobservable and set by the shortest rotation),
//                                       only for frames where the tool was found
//                     tool/tip_vanishing_point, tool/tip_apparent_width (geometry_msgs/PointStamped)
//                     tool/pose_filtered (geometry_msgs/PoseStamped, with ~temporal_filter: every frame once
//                                       the filter has started, predicted through frames without the tool)
//                     tool/confidence  (std_msgs/Float64 in [0, 1], every frame; 0 = not found)
//                     tool/status      (std_msgs/String, every frame: "found" or why not)
// All in the image's frame and stamp. A frame is dropped with a warning (throttled per reason) when it
// arrives before a CameraInfo and trocar, has another encoding, a data size that does not match
// step × height, or a size other than the CameraInfo's; a CameraInfo with another distortion model
// or a non-finite K is dropped likewise and the last good one kept.
#include <cv_bridge/cv_bridge.h>
#include <Eigen/Geometry>
#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/PoseStamped.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <std_msgs/Float64.h>
#include <std_msgs/String.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "tessera/common/error.hpp"
#include "tessera/vision/tip_filter.hpp"
#include "tessera/vision/tracker.hpp"

namespace {

using namespace tessera;
namespace enc = sensor_msgs::image_encodings;

[[noreturn]] void reject(const std::string& why, const std::string& field) {
  throw Error(why, ErrorContext{"", 0, field, -1});
}

render::CameraModel camera_from_info(const sensor_msgs::CameraInfo& info) {
  render::CameraModel c;
  c.width_px = static_cast<int>(info.width);
  c.height_px = static_cast<int>(info.height);
  c.fx_px = info.K[0], c.cx_px = info.K[2], c.fy_px = info.K[4], c.cy_px = info.K[5];
  if (info.K[1] != 0 || info.K[3] != 0 || info.K[6] != 0 || info.K[7] != 0 || info.K[8] != 1)
    reject("K must be [fx 0 cx; 0 fy cy; 0 0 1]", "camera_info.K");
  const bool none = info.D.empty() || std::all_of(info.D.begin(), info.D.end(), [](double d) { return d == 0; });
  if (!none) {
    if (info.distortion_model != "plumb_bob" || (info.D.size() != 5))
      reject("distortion must be plumb_bob [k1, k2, p1, p2, k3], got '" + info.distortion_model + "'",
             "camera_info.distortion_model");
    c.distortion = {info.D[0], info.D[1], info.D[2], info.D[3], info.D[4]};
  }
  c.validate();
  return c;
}

class ToolTracker {
 public:
  ToolTracker(ros::NodeHandle& nh, ros::NodeHandle& pnh) : diameter_m_(pnh.param("tool_diameter_m", 0.005)) {
    if (!(diameter_m_ > 0)) throw Error("must be positive", ErrorContext{"", 0, "~tool_diameter_m", -1});
    pose_pub_ = nh.advertise<geometry_msgs::PoseStamped>("tool/pose", 10);
    use_filter_ = pnh.param("temporal_filter", false);
    if (use_filter_) filtered_pub_ = nh.advertise<geometry_msgs::PoseStamped>("tool/pose_filtered", 10);
    vp_pub_ = nh.advertise<geometry_msgs::PointStamped>("tool/tip_vanishing_point", 10);
    width_pub_ = nh.advertise<geometry_msgs::PointStamped>("tool/tip_apparent_width", 10);
    confidence_pub_ = nh.advertise<std_msgs::Float64>("tool/confidence", 10);
    status_pub_ = nh.advertise<std_msgs::String>("tool/status", 10);
    info_sub_ = nh.subscribe("laparoscope/camera_info", 2, &ToolTracker::on_info, this);
    trocar_sub_ = nh.subscribe("laparoscope/trocar_position", 2, &ToolTracker::on_trocar, this);
    image_sub_ = nh.subscribe("laparoscope/image_raw", 1, &ToolTracker::on_image, this);
  }

 private:
  void on_info(const sensor_msgs::CameraInfo::ConstPtr& msg) {
    try {
      const render::CameraModel c = camera_from_info(*msg);
      if (!camera_ || !same(*camera_, c)) {
        camera_ = c;
        tracker_.reset();
      }
    } catch (const Error& e) {
      warn("camera info", e);
    }
  }

  void on_trocar(const geometry_msgs::PointStamped::ConstPtr& msg) {
    const Eigen::Vector3d t(msg->point.x, msg->point.y, msg->point.z);
    if (!t.allFinite()) return warn("trocar position", Error("not finite", ErrorContext{"", 0, "trocar.point", -1}));
    if (trocar_camera_m_ && *trocar_camera_m_ == t) return;
    trocar_camera_m_ = t;
    tracker_.reset();
  }

  void on_image(const sensor_msgs::Image::ConstPtr& msg) {
    try {
      if (!camera_ || !trocar_camera_m_) reject("no camera_info and trocar_position received yet", "image.camera_info");
      if (msg->encoding != enc::RGB8 && msg->encoding != enc::BGR8 && msg->encoding != enc::RGBA8 &&
          msg->encoding != enc::BGRA8)
        reject("encoding '" + msg->encoding + "' is not 8-bit colour", "image.encoding");
      const std::size_t row_bytes = static_cast<std::size_t>(msg->width) * enc::numChannels(msg->encoding);
      if (msg->width == 0 || msg->height == 0 || msg->step < row_bytes ||
          msg->data.size() != static_cast<std::size_t>(msg->step) * msg->height)
        reject("data size does not match step x height (or the image is empty)", "image.data");
      if (static_cast<int>(msg->width) != camera_->width_px || static_cast<int>(msg->height) != camera_->height_px)
        reject("image size differs from the camera_info's", "image.size");
      if (!tracker_) {
        vision::TrackerParams p;
        p.camera = *camera_;
        p.trocar_camera_m = *trocar_camera_m_;
        p.tool_diameter_m = diameter_m_;
        tracker_ = std::make_unique<vision::Tracker>(p);
        if (use_filter_) filter_ = std::make_unique<vision::TipFilter>(p.trocar_camera_m, p.camera.fx_px);
      }
      const cv_bridge::CvImageConstPtr rgb = cv_bridge::toCvShare(msg, enc::RGB8);
      const vision::TrackResult r = tracker_->track(rgb->image);
      publish(msg->header, r);
      if (filter_) filter(msg->header, r);
    } catch (const Error& e) {
      warn("image", e);
    } catch (const cv_bridge::Exception& e) {
      warn("image", Error(e.what(), ErrorContext{"", 0, "image.cv_bridge", -1}));
    }
  }

  void publish(const std_msgs::Header& header, const vision::TrackResult& r) {
    std_msgs::Float64 confidence;
    confidence.data = r.found ? r.confidence : 0.0;
    confidence_pub_.publish(confidence);
    std_msgs::String status;
    status.data = vision::to_string(r.status);
    status_pub_.publish(status);
    if (!r.found) return;
    geometry_msgs::PoseStamped pose;
    pose.header = header;
    const Eigen::Vector3d& tip = r.fused.tip_m;
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), r.fused.axis);
    pose.pose.position.x = tip.x(), pose.pose.position.y = tip.y(), pose.pose.position.z = tip.z();
    pose.pose.orientation.w = q.w(), pose.pose.orientation.x = q.x();
    pose.pose.orientation.y = q.y(), pose.pose.orientation.z = q.z();
    pose_pub_.publish(pose);
    auto point = [&](ros::Publisher& pub, const Eigen::Vector3d& p) {
      geometry_msgs::PointStamped m;
      m.header = header;
      m.point.x = p.x(), m.point.y = p.y(), m.point.z = p.z();
      pub.publish(m);
    };
    if (r.vanishing_point.valid) point(vp_pub_, r.vanishing_point.tip_m);
    if (r.apparent_width.valid) point(width_pub_, r.apparent_width.tip_m);
  }

  void filter(const std_msgs::Header& header, const vision::TrackResult& r) {
    vision::FilteredTip out;
    try {
      out = filter_->update(header.stamp.toSec(), &r);
    } catch (const Error& e) {  // the stamps went back (e.g. a bag restarted): start again
      warn("frame for the temporal filter", e);
      filter_->reset();
      out = filter_->update(header.stamp.toSec(), &r);
    }
    if (!out.valid) return;
    geometry_msgs::PoseStamped pose;
    pose.header = header;
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), out.axis);
    pose.pose.position.x = out.tip_m.x(), pose.pose.position.y = out.tip_m.y(), pose.pose.position.z = out.tip_m.z();
    pose.pose.orientation.w = q.w(), pose.pose.orientation.x = q.x();
    pose.pose.orientation.y = q.y(), pose.pose.orientation.z = q.z();
    filtered_pub_.publish(pose);
  }

  static bool same(const render::CameraModel& a, const render::CameraModel& b) {
    return a.width_px == b.width_px && a.height_px == b.height_px && a.fx_px == b.fx_px && a.fy_px == b.fy_px &&
           a.cx_px == b.cx_px && a.cy_px == b.cy_px && a.distortion.k1 == b.distortion.k1 &&
           a.distortion.k2 == b.distortion.k2 && a.distortion.p1 == b.distortion.p1 &&
           a.distortion.p2 == b.distortion.p2 && a.distortion.k3 == b.distortion.k3;
  }

  // Throttled per offending field, so one kind of bad input cannot hide another.
  void warn(const std::string& what, const Error& e) {
    const ros::WallTime now = ros::WallTime::now();
    ros::WallTime& last = last_warning_[e.context().field];
    if (last.isZero() || (now - last).toSec() >= 1.0) {
      last = now;
      ROS_WARN("tool_tracker: dropped %s: %s", what.c_str(), e.what());
    }
  }

  double diameter_m_;
  std::optional<render::CameraModel> camera_;
  std::optional<Eigen::Vector3d> trocar_camera_m_;
  std::unique_ptr<vision::Tracker> tracker_;
  bool use_filter_ = false;
  std::unique_ptr<vision::TipFilter> filter_;
  ros::Publisher filtered_pub_;
  ros::Publisher pose_pub_, vp_pub_, width_pub_, confidence_pub_, status_pub_;
  ros::Subscriber info_sub_, trocar_sub_, image_sub_;
  std::map<std::string, ros::WallTime> last_warning_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "tool_tracker");
  ros::NodeHandle nh, pnh("~");
  try {
    ToolTracker node(nh, pnh);
    ros::spin();
  } catch (const tessera::Error& e) {
    ROS_FATAL("tool_tracker: %s", e.what());
    return 1;
  }
  return 0;
}
