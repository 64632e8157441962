// Renders known scenes offscreen and checks pixels at image positions worked out by hand from
// the camera model (pinhole / orthographic), with DISPLAY unset.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include "render/renderer.hpp"

namespace tr = tracklab::render;
namespace fs = std::filesystem;

namespace {

const tr::Rgba kBoxColor{0.2f, 0.4f, 0.9f, 1};

// The lit colour of a face with normal n: ambient + diffuse * max(0, n.l), per the renderer's
// fixed-function model (no specular, no global ambient).
Eigen::Vector3d lit(const tr::Rgba& c, const Eigen::Vector3d& n, const tr::RenderOptions& o) {
  const double k = o.ambient + o.diffuse * std::max(0.0, n.dot(o.light_direction.normalized()));
  return Eigen::Vector3d(c[0], c[1], c[2]) * k * 255.0;
}

Eigen::Vector3d rgb(const tr::Rgba& c) {
  return Eigen::Vector3d(c[0], c[1], c[2]) * 255.0;
}

Eigen::Vector3d at(const tr::Image& img, double u, double v) {
  const auto* p = img.pixel(int(std::floor(u)), int(std::floor(v)));
  return {double(p[0]), double(p[1]), double(p[2])};
}

// 8-bit quantisation of the colour and of the light term: within 3 levels per channel.
constexpr double kColourTol = 3.0;

void expect_colour(const tr::Image& img, double u, double v, const Eigen::Vector3d& want,
                   double tol = kColourTol) {
  const Eigen::Vector3d got = at(img, u, v);
  EXPECT_LE((got - want).cwiseAbs().maxCoeff(), tol)
      << "pixel (" << u << ", " << v << ") is " << got.transpose() << ", want " << want.transpose();
}

tr::Shape box(const Eigen::Vector3d& centre, const Eigen::Vector3d& size, const tr::Rgba& c) {
  tr::Shape s;
  s.kind = tr::Shape::Kind::box;
  s.size = size;
  s.color = c;
  s.pose = Eigen::Translation3d(centre) * Eigen::Isometry3d::Identity();
  return s;
}

class RendererTest : public ::testing::Test {
 protected:
  void SetUp() override { unsetenv("DISPLAY"); }
};

// Camera 10 m above the origin looking straight down (+y up in the image), 50 degree vertical
// field of view: a point (X, Y, Z) lands at u = W/2 + f X / (10 - Z), v = H/2 - f Y / (10 - Z)
// with f = (H/2) / tan(25 deg).
struct DownCamera {
  int w = 640, h = 480;
  double f = (480 / 2.0) / std::tan(25.0 * M_PI / 180.0);
  double u(double x, double z = 0) const { return w / 2.0 + f * x / (10 - z); }
  double v(double y, double z = 0) const { return h / 2.0 - f * y / (10 - z); }
};

tr::Scene known_scene() {
  tr::Scene s;
  s.show_hud = false;
  s.world.push_back(box({1, 0.5, 0.25}, {1, 1, 0.5}, kBoxColor));
  s.reference.points = {{-2, -0.5}, {2, -0.5}};
  s.reference.width_px = 9;  // 6 px at 480 px high: the centre row is fully covered
  return s;
}

}  // namespace

TEST_F(RendererTest, FixedCameraPutsBoxFloorAndReferenceWhereTheGeometrySays) {
  const DownCamera cam;
  tr::RenderOptions o;
  o.width = cam.w, o.height = cam.h;
  o.camera = tr::parse_camera("fixed:0,0,10:0,0,0");
  tr::Renderer r(o);
  const tr::Image img = r.render(known_scene());
  ASSERT_EQ(img.width, 640);
  ASSERT_EQ(img.height, 480);

  // Box top face (z = 0.5) centre, and a point near its corner (1.4, 0.9).
  expect_colour(img, cam.u(1, 0.5), cam.v(0.5, 0.5), lit(kBoxColor, {0, 0, 1}, o));
  expect_colour(img, cam.u(1.4, 0.5), cam.v(0.9, 0.5), lit(kBoxColor, {0, 0, 1}, o));
  // Beyond the box's outermost projected edge (x = 1.5 at z = 0.5, u ~ 401): floor again.
  expect_colour(img, cam.u(1.5, 0.5) + 8, cam.v(0.5, 0.5), rgb(o.floor));
  // Floor in the middle of a 1 m grid cell, away from every line.
  expect_colour(img, cam.u(-1.5), cam.v(1.5), rgb(o.floor));
  // A grid line (x = -1) is darker than the floor around it.
  EXPECT_LT(at(img, cam.u(-1), cam.v(1.5)).sum(), rgb(o.floor).sum() - 30);
  // The reference line along y = -0.5, on its centre row; the floor 0.4 m off it.
  expect_colour(img, cam.u(-1.5), cam.v(-0.5), rgb(known_scene().reference.color), 12);
  expect_colour(img, cam.u(-1.5), cam.v(-0.9), rgb(o.floor));
  // project() agrees with the hand-made pinhole model.
  const Eigen::Vector2d p = tr::project(tr::resolve_view(o.camera, known_scene(), cam.w, cam.h),
                                        {1, 0.5, 0.5}, cam.w, cam.h);
  EXPECT_NEAR(p.x(), cam.u(1, 0.5), 1e-6);
  EXPECT_NEAR(p.y(), cam.v(0.5, 0.5), 1e-6);
}

TEST_F(RendererTest, ObliqueFixedCameraSeesTheOriginAtTheImageCentre) {
  // Eye (0, -6, 6) looking at the origin: the origin is at the centre, +x goes right; a point at
  // (1, 0, 0) is at depth 6 sqrt(2) along the optical axis, so u = W/2 + f / (6 sqrt 2).
  tr::RenderOptions o;
  o.width = 640, o.height = 480;
  o.camera = tr::parse_camera("fixed:0,-6,6:0,0,0");
  tr::Scene s;
  s.show_hud = false;
  s.world.push_back(box({0, 0, 0.05}, {0.4, 0.4, 0.1}, kBoxColor));
  s.world.push_back(box({1, 0, 0.05}, {0.2, 0.2, 0.1}, {0.9f, 0.8f, 0.1f, 1}));
  const tr::Image img = tr::Renderer(o).render(s);
  const double f = 240 / std::tan(25.0 * M_PI / 180.0);
  // The top face (z = 0.1) near the image centre: normal +z, lit as such.
  const Eigen::Vector2d c =
      tr::project(tr::resolve_view(o.camera, s, 640, 480), {0, 0, 0.1}, 640, 480);
  expect_colour(img, c.x(), c.y(), lit(kBoxColor, {0, 0, 1}, o));
  EXPECT_NEAR(c.x(), 320, 1e-9);
  // The yellow box at x = 1: u from the hand formula, on the row of the image centre (+-4 px,
  // since its top is 0.1 m above the floor).
  const double u = 320 + f * 1 / (6 * std::sqrt(2.0));
  bool yellow = false;
  for (int dv = -4; dv <= 4; ++dv) {
    const Eigen::Vector3d p = at(img, u, 240 + dv);
    yellow |= p.x() > 150 && p.y() > 130 && p.z() < 60;
  }
  EXPECT_TRUE(yellow) << "no yellow near (" << u << ", 240)";
}

TEST_F(RendererTest, TopDownFramesTheReferenceAndTheRobot) {
  // Reference square [0,4]^2 -> box grown by 0.05 * 4 + 0.5 = 0.7 m per side: [-0.7, 4.7]^2,
  // 5.4 m high; 1280x720 is wider, so 720 px span 5.4 m: 133.3 px/m, centred on (2, 2).
  tr::RenderOptions o;  // 1280x720, top-down by default
  tr::Scene s;
  s.show_hud = false;
  s.reference.points = {{0, 0}, {4, 0}, {4, 4}, {0, 4}, {0, 0}};
  s.reference.width_px = 6;
  tr::Robot robot;
  robot.pose = Eigen::Translation3d(2, 2, 0) * Eigen::Isometry3d::Identity();
  robot.shapes.push_back(box({2, 2, 0.15}, {0.4, 0.3, 0.3}, kBoxColor));
  s.robots.push_back(robot);
  s.show_legend = false;
  tr::Renderer r(o);
  const tr::Image img = r.render(s);
  ASSERT_EQ(img.width, 1280);
  ASSERT_EQ(img.height, 720);
  const double k = 720 / 5.4;
  auto u = [&](double x) { return 640 + (x - 2) * k; };
  auto v = [&](double y) { return 360 - (y - 2) * k; };
  expect_colour(img, u(2), v(2), lit(kBoxColor, {0, 0, 1}, o));  // robot, seen from above
  expect_colour(img, u(2.5), v(0), rgb(s.reference.color), 12);  // bottom side of the square
  expect_colour(img, u(4), v(1.5), rgb(s.reference.color), 12);  // right side
  expect_colour(img, u(2.5), v(2.5), rgb(o.floor));              // inside, mid-cell
  expect_colour(img, u(-0.5), v(0.5), rgb(o.floor));             // outside, mid-cell
  // The whole reference is in the picture, with the margin: corners are > 90 px from the edges.
  EXPECT_GT(u(0), 90);
  EXPECT_GT(v(0), 90);
  EXPECT_LT(v(0), 720 - 90);
}

TEST_F(RendererTest, ChaseCameraKeepsTheRobotInTheMiddleColumn) {
  tr::RenderOptions o;
  o.width = 640, o.height = 480;
  o.camera = tr::parse_camera("chase");
  tr::Scene s;
  s.show_hud = false;
  tr::Robot robot;
  // Heading +y: the camera sits 2.5 m behind (south) and looks north.
  robot.pose =
      Eigen::Translation3d(3, -1, 0) * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
  robot.shapes.push_back(box({3, -1, 0.15}, {0.3, 0.4, 0.3}, kBoxColor));
  s.robots.push_back(robot);
  const tr::Image img = tr::Renderer(o).render(s);
  const Eigen::Vector2d p =
      tr::project(tr::resolve_view(o.camera, s, 640, 480), {3, -1, 0.15}, 640, 480);
  EXPECT_NEAR(p.x(), 320, 1e-6);  // camera, robot and look-at point in one vertical plane
  // The ray from the eye (3, -3.5, 1.5) to the box centre enters through the face at y = -1.2
  // (at z = 1.5 - 1.35 * 2.3 / 2.5 = 0.26, inside 0..0.3): normal -y, away from the light.
  expect_colour(img, 320, p.y(), lit(kBoxColor, {0, -1, 0}, o));
}

TEST_F(RendererTest, CameraNamesAreValidated) {
  try {
    tr::parse_camera("orbit");
    FAIL() << "an unknown camera was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    for (const char* name : {"orbit", "top-down", "follow", "chase", "fixed"}) {
      EXPECT_NE(m.find(name), std::string::npos) << m;
    }
  }
  EXPECT_THROW(tr::parse_camera("fixed:1,2,3"), std::invalid_argument);
  EXPECT_THROW(tr::parse_camera("fixed:1,2:0,0,0"), std::invalid_argument);
  EXPECT_THROW(tr::parse_camera("follow:x"), std::invalid_argument);
  EXPECT_EQ(tr::parse_camera("follow:2").robot, 2);
  EXPECT_EQ(tr::parse_camera("top-down").mode, tr::CameraSpec::Mode::top_down);
  // Following a robot the scene lacks is an error, not a crash.
  tr::RenderOptions o;
  o.width = 64, o.height = 48;
  o.camera = tr::parse_camera("follow:1");
  tr::Renderer r(o);
  EXPECT_THROW(r.render(tr::Scene{}), std::invalid_argument);
}

TEST_F(RendererTest, BadSizesAndFontsAreRejected) {
  tr::RenderOptions o;
  o.width = 0;
  EXPECT_THROW(tr::Renderer{o}, std::runtime_error);
  o.width = 640, o.height = -2;
  EXPECT_THROW(tr::Renderer{o}, std::runtime_error);
  o.height = 480;
  o.font = "/nonexistent/font.ttf";
  EXPECT_THROW(tr::Renderer{o}, std::runtime_error);
}

TEST_F(RendererTest, MeshesLoadOrFailWithTheFileName) {
  const fs::path dir = fs::path(TRACKLAB_BINARY_DIR) / "render_test_meshes";
  fs::create_directories(dir);
  // A unit-square slab 1 x 1 x 0.2 (top at z = 0.2) as ASCII STL: only the top needs to be seen.
  const fs::path good = dir / "slab.stl";
  {
    std::ofstream f(good);
    f << "solid slab\n";
    auto tri = [&](Eigen::Vector3d n, Eigen::Vector3d a, Eigen::Vector3d b, Eigen::Vector3d c) {
      f << "facet normal " << n.transpose() << "\n outer loop\n";
      for (const auto& p : {a, b, c}) f << "  vertex " << p.transpose() << "\n";
      f << " endloop\nendfacet\n";
    };
    const double h = 0.2;
    tri({0, 0, 1}, {-0.5, -0.5, h}, {0.5, -0.5, h}, {0.5, 0.5, h});
    tri({0, 0, 1}, {-0.5, -0.5, h}, {0.5, 0.5, h}, {-0.5, 0.5, h});
    tri({0, 0, -1}, {-0.5, -0.5, 0}, {0.5, 0.5, 0}, {0.5, -0.5, 0});
    tri({0, 0, -1}, {-0.5, -0.5, 0}, {-0.5, 0.5, 0}, {0.5, 0.5, 0});
    f << "endsolid slab\n";
  }
  const fs::path garbage = dir / "garbage.stl";
  std::ofstream(garbage) << "this is not a mesh\n";

  tr::RenderOptions o;
  o.width = 640, o.height = 480;
  o.camera = tr::parse_camera("fixed:0,0,10:0,0,0");
  tr::Renderer r(o);
  auto scene_with = [](const fs::path& mesh) {
    tr::Scene s;
    s.show_hud = false;
    tr::Shape m;
    m.kind = tr::Shape::Kind::mesh;
    m.mesh = mesh.string();
    m.color = kBoxColor;
    m.pose = Eigen::Translation3d(-1, 1, 0) * Eigen::Isometry3d::Identity();
    s.world.push_back(m);
    return s;
  };
  for (const fs::path& bad : {dir / "missing.stl", garbage}) {
    try {
      r.prepare(scene_with(bad));
      FAIL() << bad << " was accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
    }
  }
  ASSERT_NO_THROW(r.prepare(scene_with(good)));
  const tr::Image img = r.render(scene_with(good));
  const DownCamera cam;
  expect_colour(img, cam.u(-1, 0.2), cam.v(1, 0.2), lit(kBoxColor, {0, 0, 1}, o));
  expect_colour(img, cam.u(-1.2, 0.2), cam.v(1.3, 0.2), lit(kBoxColor, {0, 0, 1}, o));
}

TEST_F(RendererTest, HudAndLegendDrawTextInTheirPanels) {
  tr::RenderOptions o;
  o.width = 1280, o.height = 720;
  tr::Scene s;
  s.reference.points = {{0, 0}, {4, 0}};
  tr::Robot robot;
  robot.name = "lacr";
  robot.status.v_cmd = 0.3;
  robot.status.position_error = 0.012;
  s.robots.push_back(robot);
  s.time = 12.5;
  const auto lines = tr::hud_lines(s);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "t = 12.50 s");
  EXPECT_NE(lines[1].find("lacr"), std::string::npos);
  EXPECT_NE(lines[1].find("0.300 m/s"), std::string::npos);
  EXPECT_NE(lines[1].find("0.012 m"), std::string::npos);

  tr::Renderer r(o);
  auto bright_pixels = [](const tr::Image& img, int x0, int y0, int x1, int y1) {
    int n = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) n += img.pixel(x, y)[0] > 200 && img.pixel(x, y)[2] > 200;
    return n;
  };
  // The HUD is at the top left, the legend at the bottom right; both white text on a dark panel.
  const tr::Image with = r.render(s);
  s.show_hud = false;
  s.show_legend = false;
  const tr::Image without = r.render(s);
  const int hud_with = bright_pixels(with, 20, 20, 200, 50);
  const int legend_with = bright_pixels(with, 1160, 640, 1270, 710);
  EXPECT_GT(hud_with, 50);
  EXPECT_GT(legend_with, 20);
  // Without the overlays the same places are plain floor (bright everywhere): the panel darkens.
  EXPECT_GT(bright_pixels(without, 20, 20, 200, 50), hud_with);
  // The panel is darker than the floor where there is no glyph (just inside its left edge).
  EXPECT_LT(at(with, 14, 30).sum(), at(without, 14, 30).sum() - 150);
}

TEST_F(RendererTest, EdgesAreAntiAliased) {
  // An edge of the box, seen top-down, has pixels whose colour lies between box and floor.
  for (int samples : {1, 4}) {
    tr::RenderOptions o;
    o.width = 640, o.height = 480;
    o.samples = samples;
    o.camera = tr::parse_camera("fixed:0,0,10:0,0,0");
    tr::Scene s = known_scene();
    // Rotated so its edges are not pixel-aligned.
    s.world[0].pose =
        Eigen::Translation3d(1, 0.5, 0.25) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
    tr::Renderer r(o);
    const tr::Image img = r.render(s);
    // Along row v: floor -> reference-free floor -> box, count the distinct "in between" values.
    std::set<int> between;
    const int v = int(DownCamera().v(0.5, 0.5));
    for (int u = 300; u < 460; ++u) {
      const int g = img.pixel(u, v)[1];
      if (g > 95 && g < 230) between.insert(g);
    }
    if (samples > 1) {
      EXPECT_GE(between.size(), 2u) << "no intermediate colours with " << samples << " samples";
      EXPECT_EQ(r.samples(), samples);
    }
    // The reference line's border is blended in both modes (smooth lines or multisampling).
    std::set<int> line_between;
    const int u = int(DownCamera().u(-1.5));
    for (int vv = int(DownCamera().v(-0.5)) - 8; vv < int(DownCamera().v(-0.5)) + 8; ++vv) {
      const int g = img.pixel(u, vv)[1];
      if (g > 20 && g < 225) line_between.insert(g);
    }
    EXPECT_GE(line_between.size(), 1u) << "hard line edges with " << samples << " samples";
  }
}

TEST_F(RendererTest, PngRoundTripsAndUnwritablePathsFail) {
  tr::RenderOptions o;
  o.width = 320, o.height = 240;
  const tr::Image img = tr::Renderer(o).render(known_scene());
  const fs::path file = fs::path(TRACKLAB_BINARY_DIR) / "render_test_snapshot.png";
  tr::write_png(img, file);
  const tr::Image back = tr::read_png(file);
  EXPECT_EQ(back.width, 320);
  EXPECT_EQ(back.height, 240);
  EXPECT_EQ(back.rgba, img.rgba);
  EXPECT_THROW(tr::write_png(img, "/nonexistent-dir/x.png"), std::runtime_error);
  EXPECT_THROW(tr::check_writable("/nonexistent-dir/x.png"), std::runtime_error);
  EXPECT_NO_THROW(tr::check_writable(file));
  EXPECT_TRUE(fs::exists(file));
}
