// endoscope_camera — the virtual laparoscope: renders render::LapScene (endoscope at the world origin,
// trocar, instrument, 30°-inclined tissue board) from the endoscope at a fixed rate. No geometry here:
// the scene, trocar kinematics, renderer and sensor model are the core library's.
//
// Parameters (private):
//   ~rate_Hz            frames per second (default 10)
//   ~width_px, ~height_px, ~hfov_deg   image size and horizontal field of view (640, 480, 70)
//   ~distortion         plumb_bob [k1, k2, p1, p2, k3] rendered into the image (default zeros)
//   ~tool_diameter_m    instrument shaft diameter (0.005)
//   ~defocus_sigma_px, ~noise_sd_levels, ~seed   render::SensorModel (0, 0, 1)
//   ~frame_id           camera optical frame id (default laparoscope_optical)
// Topics: subscribes  tessera/instrument/pose_cmd  (geometry_msgs/PoseStamped in "world"; the tip goes
//                     to its origin through the trocar, roll from its x axis: trocar_state_for_tool_pose)
//         publishes   laparoscope/image_raw         (sensor_msgs/Image, rgb8)
//                     laparoscope/camera_info       (sensor_msgs/CameraInfo: K, plumb_bob D, R = I, P = [K | 0])
//                     laparoscope/trocar_position   (geometry_msgs/PointStamped, camera frame, latched)
//                     laparoscope/tool_tip_ground_truth (geometry_msgs/PoseStamped, camera frame: the tip,
//                                                    z axis = shaft axis), same stamp as its image
// A bad pose command (NaN, non-unit quaternion, wrong frame, tip at or behind the trocar) is rejected
// with a warning (throttled per field) and the last good one is kept.
#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/PoseStamped.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include <map>
#include <string>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/render/laparoscopy.hpp"
#include "tessera/world/tool_command.hpp"

namespace {

using namespace tessera;

render::LapSceneSpec spec_from_params(ros::NodeHandle& pnh) {
  const double diameter_m = pnh.param("tool_diameter_m", 0.005);
  render::LapSceneSpec spec = render::default_lap_scene(diameter_m);
  spec.camera = render::CameraModel::from_horizontal_fov(pnh.param("width_px", 640), pnh.param("height_px", 480),
                                                         pnh.param("hfov_deg", 70.0) * M_PI / 180);
  std::vector<double> d;
  if (pnh.getParam("distortion", d)) {
    if (d.size() != 5) throw Error("expected [k1, k2, p1, p2, k3]", ErrorContext{"", 0, "~distortion", -1});
    spec.camera.distortion = {d[0], d[1], d[2], d[3], d[4]};
  }
  spec.camera.validate();
  return spec;
}

class EndoscopeCamera {
 public:
  EndoscopeCamera(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : scene_(spec_from_params(pnh)), frame_id_(pnh.param("frame_id", std::string("laparoscope_optical"))) {
    render::SensorModel sensor;
    sensor.defocus_sigma_px = pnh.param("defocus_sigma_px", 0.0);
    sensor.noise_sd_levels = pnh.param("noise_sd_levels", 0.0);
    sensor.seed = static_cast<std::uint64_t>(pnh.param("seed", 1));
    scene_.renderer().set_sensor(sensor);
    const double rate_Hz = pnh.param("rate_Hz", 10.0);
    if (!(rate_Hz > 0 && rate_Hz <= 1000)) throw Error("must be in (0, 1000]", ErrorContext{"", 0, "~rate_Hz", -1});

    image_pub_ = nh.advertise<sensor_msgs::Image>("laparoscope/image_raw", 2);
    info_pub_ = nh.advertise<sensor_msgs::CameraInfo>("laparoscope/camera_info", 2);
    truth_pub_ = nh.advertise<geometry_msgs::PoseStamped>("laparoscope/tool_tip_ground_truth", 10);
    trocar_pub_ = nh.advertise<geometry_msgs::PointStamped>("laparoscope/trocar_position", 1, /*latch=*/true);
    pose_sub_ = nh.subscribe("tessera/instrument/pose_cmd", 10, &EndoscopeCamera::on_pose, this);
    geometry_msgs::PointStamped trocar;
    trocar.header.frame_id = frame_id_;
    trocar.header.stamp = ros::Time::now();
    const Eigen::Vector3d t = scene_.trocar_camera_m();
    trocar.point.x = t.x(), trocar.point.y = t.y(), trocar.point.z = t.z();
    trocar_pub_.publish(trocar);
    timer_ = nh.createTimer(ros::Duration(1.0 / rate_Hz), &EndoscopeCamera::on_timer, this);
  }

 private:
  void on_pose(const geometry_msgs::PoseStamped::ConstPtr& msg) {
    const auto& p = msg->pose.position;
    const auto& o = msg->pose.orientation;
    try {
      const Eigen::Isometry3d T = world::validate_pose_command(
          {p.x, p.y, p.z}, Eigen::Quaterniond(o.w, o.x, o.y, o.z), msg->header.frame_id, "world");
      scene_.set_tool(render::trocar_state_for_tool_pose(scene_.spec().T_world_trocar, T));
    } catch (const Error& e) {
      const ros::WallTime now = ros::WallTime::now();
      ros::WallTime& last = last_warning_[e.context().field];
      if (last.isZero() || (now - last).toSec() >= 1.0) {
        last = now;
        ROS_WARN("endoscope_camera: rejected tool pose (keeping the last good one): %s", e.what());
      }
    }
  }

  void on_timer(const ros::TimerEvent&) {
    std_msgs::Header header;
    header.stamp = ros::Time::now();
    header.frame_id = frame_id_;
    const render::Frame f = scene_.render();
    sensor_msgs::Image img;
    img.header = header;
    img.width = f.width_px;
    img.height = f.height_px;
    img.encoding = sensor_msgs::image_encodings::RGB8;
    img.step = 3 * f.width_px;
    img.data = f.rgb;
    image_pub_.publish(img);
    info_pub_.publish(camera_info(header));

    geometry_msgs::PoseStamped truth;
    truth.header = header;
    const Eigen::Vector3d tip = scene_.tip_camera_m();
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), scene_.axis_camera());
    truth.pose.position.x = tip.x(), truth.pose.position.y = tip.y(), truth.pose.position.z = tip.z();
    truth.pose.orientation.w = q.w(), truth.pose.orientation.x = q.x();
    truth.pose.orientation.y = q.y(), truth.pose.orientation.z = q.z();
    truth_pub_.publish(truth);
  }

  sensor_msgs::CameraInfo camera_info(const std_msgs::Header& header) const {
    const render::CameraModel& c = scene_.spec().camera;
    sensor_msgs::CameraInfo info;
    info.header = header;
    info.width = c.width_px;
    info.height = c.height_px;
    info.distortion_model = "plumb_bob";
    info.D = {c.distortion.k1, c.distortion.k2, c.distortion.p1, c.distortion.p2, c.distortion.k3};
    info.K = {c.fx_px, 0, c.cx_px, 0, c.fy_px, c.cy_px, 0, 0, 1};
    info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    info.P = {c.fx_px, 0, c.cx_px, 0, 0, c.fy_px, c.cy_px, 0, 0, 0, 1, 0};
    return info;
  }

  render::LapScene scene_;
  std::string frame_id_;
  ros::Publisher image_pub_, info_pub_, truth_pub_, trocar_pub_;
  ros::Subscriber pose_sub_;
  ros::Timer timer_;
  std::map<std::string, ros::WallTime> last_warning_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "endoscope_camera");
  ros::NodeHandle nh, pnh("~");
  try {
    EndoscopeCamera node(nh, pnh);
    ros::spin();
  } catch (const tessera::Error& e) {
    ROS_FATAL("endoscope_camera: %s", e.what());
    return 1;
  }
  return 0;
}
