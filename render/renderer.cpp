#include "render/renderer.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include "render/font.hpp"  // after GL_GLEXT_PROTOTYPES: it includes <GL/gl.h> too

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <stdexcept>
#include <unordered_map>

namespace tracklab::render {
namespace {

// Interleaved position + normal triangles in a vertex buffer.
struct GpuMesh {
  GLuint vbo = 0;
  GLsizei vertices = 0;
};

using Vertices = std::vector<float>;  // x y z nx ny nz per vertex

void push_vertex(Vertices& v, const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  v.insert(v.end(),
           {float(p.x()), float(p.y()), float(p.z()), float(n.x()), float(n.y()), float(n.z())});
}

Vertices unit_box() {
  Vertices v;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sign;
      const Eigen::Vector3d a = Eigen::Vector3d::Unit((axis + 1) % 3) * 0.5;
      const Eigen::Vector3d b = Eigen::Vector3d::Unit((axis + 2) % 3) * 0.5 * sign;
      const Eigen::Vector3d c = n * 0.5;
      const Eigen::Vector3d q[4] = {c - a - b, c + a - b, c + a + b, c - a + b};
      for (int i : {0, 1, 2, 0, 2, 3}) push_vertex(v, q[i], n);
    }
  }
  return v;
}

// Radius 1, length 1 along z, centred (as URDF cylinders are).
Vertices unit_cylinder(int segments) {
  Vertices v;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  for (int i = 0; i < segments; ++i) {
    const double a0 = 2 * M_PI * i / segments, a1 = 2 * M_PI * (i + 1) / segments;
    const Eigen::Vector3d r0(std::cos(a0), std::sin(a0), 0), r1(std::cos(a1), std::sin(a1), 0);
    const Eigen::Vector3d b0 = r0 - 0.5 * up, b1 = r1 - 0.5 * up, t0 = r0 + 0.5 * up,
                          t1 = r1 + 0.5 * up;
    push_vertex(v, b0, r0), push_vertex(v, b1, r1), push_vertex(v, t1, r1);
    push_vertex(v, b0, r0), push_vertex(v, t1, r1), push_vertex(v, t0, r0);
    push_vertex(v, 0.5 * up, up), push_vertex(v, t0, up), push_vertex(v, t1, up);
    push_vertex(v, -0.5 * up, -up), push_vertex(v, b1, -up), push_vertex(v, b0, -up);
  }
  return v;
}

Vertices unit_sphere(int slices, int stacks) {
  Vertices v;
  auto at = [&](int i, int j) {
    const double phi = M_PI * j / stacks, lambda = 2 * M_PI * i / slices;
    return Eigen::Vector3d(std::sin(phi) * std::cos(lambda), std::sin(phi) * std::sin(lambda),
                           std::cos(phi));
  };
  for (int j = 0; j < stacks; ++j) {
    for (int i = 0; i < slices; ++i) {
      const Eigen::Vector3d p00 = at(i, j), p10 = at(i + 1, j), p01 = at(i, j + 1),
                            p11 = at(i + 1, j + 1);
      for (const auto* p : {&p00, &p01, &p11, &p00, &p11, &p10}) push_vertex(v, *p, *p);
    }
  }
  return v;
}

GpuMesh upload(const Vertices& v) {
  GpuMesh m;
  glGenBuffers(1, &m.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  m.vertices = GLsizei(v.size() / 6);
  return m;
}

void draw(const GpuMesh& m) {
  glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
  glVertexPointer(3, GL_FLOAT, 6 * sizeof(float), nullptr);
  glNormalPointer(GL_FLOAT, 6 * sizeof(float), reinterpret_cast<const void*>(3 * sizeof(float)));
  glDrawArrays(GL_TRIANGLES, 0, m.vertices);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
}

Vertices load_mesh_file(const std::string& file) {
  if (file.empty()) throw std::runtime_error("mesh shape without a file name");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw std::runtime_error("mesh '" + file + "': no such file");
  }
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(file, aiProcess_Triangulate | aiProcess_GenSmoothNormals |
                                  aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (!scene || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || scene->mNumMeshes == 0) {
    throw std::runtime_error("mesh '" + file + "': cannot load: " +
                             (scene ? std::string("no meshes") : importer.GetErrorString()));
  }
  Vertices v;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    if (!mesh->HasNormals()) continue;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines from SortByPType
      for (unsigned k = 0; k < 3; ++k) {
        const aiVector3D& p = mesh->mVertices[face.mIndices[k]];
        const aiVector3D& n = mesh->mNormals[face.mIndices[k]];
        v.insert(v.end(), {p.x, p.y, p.z, n.x, n.y, n.z});
      }
    }
  }
  if (v.empty()) throw std::runtime_error("mesh '" + file + "': has no triangles");
  return v;
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

void set_color(const Rgba& c) {
  glColor4f(c[0], c[1], c[2], c[3]);
}

void rect(float x0, float y0, float x1, float y1) {
  glBegin(GL_QUADS);
  glVertex2f(x0, y0), glVertex2f(x1, y0), glVertex2f(x1, y1), glVertex2f(x0, y1);
  glEnd();
}

}  // namespace

std::vector<std::string> hud_lines(const Scene& scene) {
  std::vector<std::string> lines{"t = " + fixed(scene.time, 2) + " s"};
  for (const auto& r : scene.robots) {
    const RobotStatus& s = r.status;
    std::string line = r.name.empty() ? "robot" : r.name;
    std::string sep = ":  ";
    auto add = [&](const char* label, const std::optional<double>& v, int dec, const char* unit) {
      if (!v) return;
      line += sep + label + " " + fixed(*v, dec) + " " + unit;
      sep = "  ";
    };
    add("v_cmd", s.v_cmd, 3, "m/s");
    add("ω_cmd", s.w_cmd, 3, "rad/s");
    add("v", s.v, 3, "m/s");
    add("ω", s.w, 3, "rad/s");
    add("error", s.position_error, 3, "m");
    lines.push_back(line);
  }
  lines.insert(lines.end(), scene.hud_extra.begin(), scene.hud_extra.end());
  return lines;
}

struct Renderer::Impl {
  RenderOptions opt;
  OSMesaContext ctx = nullptr;
  std::vector<std::uint8_t> dummy;  // OSMesa needs a bound buffer; we draw into FBOs instead
  int samples = 1;
  GLuint fbo_ms = 0, color_ms = 0, depth_ms = 0;  // multisampled target (when samples > 1)
  GLuint fbo = 0, color = 0, depth = 0;           // single-sample target read back
  GpuMesh box, cylinder, sphere;
  std::map<std::string, GpuMesh> meshes;
  std::unique_ptr<Font> font;
  double line_scale = 1;  // widths are given for 720 px high images

  // Binds the context to the calling thread for one public call.
  struct Current {
    explicit Current(Impl& impl) {
      if (!OSMesaMakeCurrent(impl.ctx, impl.dummy.data(), GL_UNSIGNED_BYTE, 4, 4)) {
        throw std::runtime_error("OSMesa: cannot make the context current");
      }
    }
    ~Current() { OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0); }
  };

  void create_targets() {
    GLint max_samples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    samples = std::clamp(opt.samples, 1, std::max(1, int(max_samples)));
    auto check = [](const char* what) {
      if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        throw std::runtime_error(std::string("OpenGL: incomplete ") + what + " framebuffer");
      }
    };
    const int w = opt.width, h = opt.height;
    if (samples > 1) {
      glGenFramebuffers(1, &fbo_ms);
      glBindFramebuffer(GL_FRAMEBUFFER, fbo_ms);
      glGenRenderbuffers(1, &color_ms);
      glBindRenderbuffer(GL_RENDERBUFFER, color_ms);
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_ms);
      glGenRenderbuffers(1, &depth_ms);
      glBindRenderbuffer(GL_RENDERBUFFER, depth_ms);
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_ms);
      check("multisampled");
    }
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glGenRenderbuffers(1, &color);
    glBindRenderbuffer(GL_RENDERBUFFER, color);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color);
    glGenRenderbuffers(1, &depth);
    glBindRenderbuffer(GL_RENDERBUFFER, depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
    check("resolve");
  }

  void prepare_meshes(const std::vector<Shape>& shapes) {
    for (const auto& s : shapes) {
      if (s.kind == Shape::Kind::mesh && !meshes.count(s.mesh)) {
        meshes[s.mesh] = upload(load_mesh_file(s.mesh));
      }
    }
  }
  void prepare(const Scene& scene) {
    prepare_meshes(scene.world);
    for (const auto& r : scene.robots) prepare_meshes(r.shapes);
  }

  void draw_shape(const Shape& s) {
    glPushMatrix();
    glMultMatrixd(s.pose.matrix().data());
    set_color(s.color);
    switch (s.kind) {
      case Shape::Kind::box:
        glScaled(s.size.x(), s.size.y(), s.size.z());
        draw(box);
        break;
      case Shape::Kind::cylinder:
        glScaled(s.size.x(), s.size.x(), s.size.z());
        draw(cylinder);
        break;
      case Shape::Kind::sphere:
        glScaled(s.size.x(), s.size.x(), s.size.x());
        draw(sphere);
        break;
      case Shape::Kind::mesh:
        glScaled(s.size.x(), s.size.y(), s.size.z());
        draw(meshes.at(s.mesh));
        break;
    }
    glPopMatrix();
  }

  void draw_polyline(const Polyline& line, double z) {
    if (line.points.size() < 2) return;
    if (samples == 1) glEnable(GL_LINE_SMOOTH);
    glLineWidth(GLfloat(std::max(1.0, line.width_px * line_scale)));
    set_color(line.color);
    glBegin(GL_LINE_STRIP);
    for (const auto& p : line.points) glVertex3d(p.x(), p.y(), z);
    glEnd();
    // Round joints: wide GL lines are separate quads, which leave notches at sharp corners.
    glPointSize(GLfloat(std::max(1.0, line.width_px * line_scale)));
    glEnable(GL_POINT_SMOOTH);
    glBegin(GL_POINTS);
    for (std::size_t i = 1; i + 1 < line.points.size(); ++i) {
      const Eigen::Vector2d a = line.points[i] - line.points[i - 1];
      const Eigen::Vector2d b = line.points[i + 1] - line.points[i];
      if (a.dot(b) < 0.9 * a.norm() * b.norm()) {
        glVertex3d(line.points[i].x(), line.points[i].y(), z);
      }
    }
    glEnd();
    glDisable(GL_POINT_SMOOTH);
    glDisable(GL_LINE_SMOOTH);
  }

  void draw_world(const Scene& scene, const View& view) {
    glMatrixMode(GL_PROJECTION);
    glLoadMatrixd(view.projection.data());
    glMatrixMode(GL_MODELVIEW);
    glLoadMatrixd(view.view.data());

    const Eigen::Vector3d l = opt.light_direction.normalized();
    const GLfloat light_pos[4] = {float(l.x()), float(l.y()), float(l.z()), 0};
    glLightfv(GL_LIGHT0, GL_POSITION, light_pos);

    glDisable(GL_LIGHTING);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    const double e = opt.floor_extent;
    if (opt.camera.mode != CameraSpec::Mode::top_down) {  // top-down clears to the floor colour
      set_color(opt.floor);
      glBegin(GL_QUADS);
      glVertex3d(-e, -e, 0), glVertex3d(e, -e, 0), glVertex3d(e, e, 0), glVertex3d(-e, e, 0);
      glEnd();
    }

    // Flat things lie on the floor in a fixed order; depth would z-fight them at a distance.
    glDisable(GL_DEPTH_TEST);
    glLineWidth(GLfloat(std::max(1.0, line_scale)));
    if (samples == 1) glEnable(GL_LINE_SMOOTH);
    set_color(opt.grid);
    glBegin(GL_LINES);
    for (int i = -int(e); i <= int(e); ++i) {
      glVertex3d(i, -e, kGridHeight), glVertex3d(i, e, kGridHeight);
      glVertex3d(-e, i, kGridHeight), glVertex3d(e, i, kGridHeight);
    }
    glEnd();
    glDisable(GL_LINE_SMOOTH);
    draw_polyline(scene.reference, kReferenceHeight);
    for (const auto& r : scene.robots) {
      draw_polyline(r.odometry_trail, kTrailHeight);
      draw_polyline(r.truth_trail, kTrailHeight);
    }

    glEnable(GL_DEPTH_TEST);
    glEnable(GL_LIGHTING);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    for (const auto& s : scene.world) draw_shape(s);
    for (const auto& r : scene.robots) {
      for (const auto& s : r.shapes) draw_shape(s);
    }
    glDisableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    glDisable(GL_LIGHTING);
    glDisable(GL_DEPTH_TEST);
  }

  void draw_overlay(const Scene& scene) {
    const int w = opt.width, h = opt.height;
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(0, w, 0, h, -1, 1);  // y down, and flipped as the world is
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    const float pad = float(font->line_height()) * 0.4f;
    const float lh = float(font->line_height());
    const Rgba panel{0.05f, 0.05f, 0.08f, 0.62f}, text{1, 1, 1, 1};

    if (scene.show_hud) {
      const auto lines = hud_lines(scene);
      int tw = 0;
      for (const auto& l : lines) tw = std::max(tw, font->width(l));
      set_color(panel);
      rect(pad, pad, pad + float(tw) + 2 * pad, pad + lh * float(lines.size()) + 2 * pad);
      for (std::size_t i = 0; i < lines.size(); ++i) {
        font->draw(lines[i], 2 * pad, 2 * pad + lh * float(i), text);
      }
    }
    if (scene.show_legend && !scene.robots.empty()) {
      struct Entry {
        std::string name;
        Rgba color;
      };
      std::vector<Entry> entries{{"reference", scene.reference.color}};
      for (const auto& r : scene.robots) {
        const std::string n = r.name.empty() ? "robot" : r.name;
        if (!r.truth_trail.points.empty() || r.odometry_trail.points.empty()) {
          entries.push_back({n, r.color});
        }
        if (!r.odometry_trail.points.empty()) {
          entries.push_back({n + " (odometry)", r.odometry_trail.color});
        }
      }
      int tw = 0;
      for (const auto& en : entries) tw = std::max(tw, font->width(en.name));
      const float swatch = lh * 1.2f;
      // Bottom right: the HUD's long lines take the top of narrow images.
      const float x1 = float(w) - pad, x0 = x1 - (float(tw) + swatch + 3 * pad);
      const float y1 = float(h) - pad, y0 = y1 - (lh * float(entries.size()) + 2 * pad);
      set_color(panel);
      rect(x0, y0, x1, y1);
      for (std::size_t i = 0; i < entries.size(); ++i) {
        const float y = y0 + pad + lh * float(i);
        set_color(entries[i].color);
        rect(x0 + pad, y + lh * 0.35f, x0 + pad + swatch, y + lh * 0.65f);
        font->draw(entries[i].name, x0 + 2 * pad + swatch, y, text);
      }
    }
  }

  void render(const Scene& scene, Image& img) {
    prepare(scene);
    View view = resolve_view(opt.camera, scene, opt.width, opt.height);
    // Drawn upside down so that glReadPixels (bottom row first) yields rows top to bottom.
    view.projection.row(1) *= -1;
    glBindFramebuffer(GL_FRAMEBUFFER, samples > 1 ? fbo_ms : fbo);
    glViewport(0, 0, opt.width, opt.height);
    const Rgba& clear = opt.camera.mode == CameraSpec::Mode::top_down ? opt.floor : opt.background;
    glClearColor(clear[0], clear[1], clear[2], 1);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    draw_world(scene, view);
    draw_overlay(scene);
    if (samples > 1) {
      glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_ms);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
      glBlitFramebuffer(0, 0, opt.width, opt.height, 0, 0, opt.width, opt.height,
                        GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    img.width = opt.width, img.height = opt.height;
    img.rgba.resize(std::size_t(opt.width) * opt.height * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, opt.width, opt.height, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
    if (GLenum err = glGetError(); err != GL_NO_ERROR) {
      throw std::runtime_error("OpenGL error " + std::to_string(err) + " while rendering");
    }
  }
};

Renderer::Renderer(const RenderOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.opt = options;
  if (options.width <= 0 || options.height <= 0 || options.width > 8192 || options.height > 8192) {
    throw std::runtime_error("render size " + std::to_string(options.width) + "x" +
                             std::to_string(options.height) + " is not within 1..8192 pixels");
  }
  m.line_scale = options.height / 720.0;
  m.dummy.assign(4 * 4 * 4, 0);
  const int attrs[] = {OSMESA_FORMAT,
                       OSMESA_RGBA,
                       OSMESA_DEPTH_BITS,
                       0,
                       OSMESA_STENCIL_BITS,
                       0,
                       OSMESA_PROFILE,
                       OSMESA_COMPAT_PROFILE,
                       0};
  m.ctx = OSMesaCreateContextAttribs(attrs, nullptr);
  if (!m.ctx) throw std::runtime_error("OSMesa: cannot create an offscreen OpenGL context");
  try {
    Impl::Current current(m);
    m.create_targets();
    m.box = upload(unit_box());
    m.cylinder = upload(unit_cylinder(40));
    m.sphere = upload(unit_sphere(32, 16));
    m.font =
        std::make_unique<Font>(options.font, std::max(10, int(std::lround(options.height / 38.0))));

    glEnable(GL_LIGHT0);
    const GLfloat black[4] = {0, 0, 0, 1};
    const GLfloat amb[4] = {options.ambient, options.ambient, options.ambient, 1};
    const GLfloat dif[4] = {options.diffuse, options.diffuse, options.diffuse, 1};
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, black);
    glLightfv(GL_LIGHT0, GL_AMBIENT, amb);
    glLightfv(GL_LIGHT0, GL_DIFFUSE, dif);
    glLightfv(GL_LIGHT0, GL_SPECULAR, black);
    glEnable(GL_COLOR_MATERIAL);
    glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_NORMALIZE);  // shapes are scaled unit primitives
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glShadeModel(GL_SMOOTH);
  } catch (...) {
    impl_->font.reset();
    OSMesaDestroyContext(m.ctx);
    throw;
  }
}

Renderer::~Renderer() {
  if (!impl_ || !impl_->ctx) return;
  try {
    Impl::Current current(*impl_);
    impl_->font.reset();  // frees its texture while the context is current
  } catch (...) {
  }
  OSMesaDestroyContext(impl_->ctx);
}

void Renderer::prepare(const Scene& scene) {
  Impl::Current current(*impl_);
  impl_->prepare(scene);
}

Image Renderer::render(const Scene& scene) {
  Image img;
  render(scene, img);
  return img;
}

void Renderer::render(const Scene& scene, Image& out) {
  Impl::Current current(*impl_);
  impl_->render(scene, out);
}

void Renderer::set_camera(const CameraSpec& camera) {
  impl_->opt.camera = camera;
}
const RenderOptions& Renderer::options() const {
  return impl_->opt;
}
int Renderer::samples() const {
  return impl_->samples;
}

std::string Renderer::gl_version() const {
  Impl::Current current(*impl_);
  const auto* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  return v ? v : "";
}

}  // namespace tracklab::render
