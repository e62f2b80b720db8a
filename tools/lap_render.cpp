// lap_render — renders the default laparoscopic scene with the tip resting on the board at a given
// board point and writes the colour image as PNG.
//   lap_render OUT.png [x_m y_m] [diameter_m]
// (x_m, y_m): offset of the touched point from the board centre, in the board plane.
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "tessera/render/laparoscopy.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: lap_render OUT.png [x_m y_m] [diameter_m]\n");
    return 2;
  }
  try {
    const double x = argc > 3 ? std::atof(argv[2]) : 0.0, y = argc > 3 ? std::atof(argv[3]) : 0.0;
    const double d = argc > 4 ? std::atof(argv[4]) : 0.005;
    tessera::render::LapScene scene(tessera::render::default_lap_scene(d));
    const Eigen::Vector3d n = scene.spec().board_normal.normalized();
    const Eigen::Vector3d e1 = Eigen::Vector3d::UnitX(), e2 = n.cross(e1);
    scene.set_tool(scene.state_touching_board(scene.spec().board_centre_m + x * e1 + y * e2));
    const tessera::render::Frame f = scene.render();
    tessera::render::write_png(argv[1], f.width_px, f.height_px, f.rgb);
    const Eigen::Vector3d tip = scene.tip_camera_m();
    std::printf("tip_camera_m %.6f %.6f %.6f\n", tip.x(), tip.y(), tip.z());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lap_render: %s\n", e.what());
    return 1;
  }
  return 0;
}
