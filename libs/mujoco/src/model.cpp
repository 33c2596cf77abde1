#include <mujoco/mujoco.h>
#include <spdlog/spdlog.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <sstream>

#include "armada/error.hpp"
#include "armada/mujoco/model.hpp"
#include "detail.hpp"

namespace armada::mujoco {

namespace detail {

spdlog::logger& logger() {
  static const std::shared_ptr<spdlog::logger> instance = [] {
    if (auto registered = spdlog::get("armada.mujoco")) return registered;
    const auto& sinks = spdlog::default_logger()->sinks();
    return std::make_shared<spdlog::logger>("armada.mujoco", sinks.begin(), sinks.end());
  }();
  return *instance;
}

namespace {
extern "C" void on_warning(const char* msg) noexcept {
  try {
    logger().warn("MuJoCo: {}", msg);
  } catch (...) {  // nothing may leave a C callback
  }
}
extern "C" void on_error(const char* msg) noexcept {
  try {
    logger().critical("MuJoCo error: {}", msg);
    logger().flush();
  } catch (...) {
  }
  std::fprintf(stderr, "armada: MuJoCo error: %s\n", msg);
  std::abort();
}
}  // namespace

void install_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_warning = on_warning;
    mju_user_error = on_error;
  });
}

}  // namespace detail

namespace {

/// MuJoCo's parser keeps global state (the last model, for mj_saveLastXML): one load at a time.
std::mutex& load_mutex() {
  static std::mutex m;
  return m;
}

/// MuJoCo's message on one line.
std::string one_line(const char* msg) {
  std::string s;
  bool space = false;
  for (const char* c = msg; *c; ++c) {
    if (*c == '\n' || *c == '\r' || *c == '\t' || *c == ' ') {
      space = !s.empty();
      continue;
    }
    if (space) s += ' ';
    space = false;
    s += *c;
  }
  return s;
}

mjModel* load(const char* filename, const mjVFS* vfs, const std::string& source) {
  detail::install_handlers();
  std::array<char, 1024> err{};
  mjModel* m = nullptr;
  {
    std::lock_guard lock(load_mutex());
    m = mj_loadXML(filename, vfs, err.data(), static_cast<int>(err.size()));
  }
  if (!m) throw input_error(source + ": MuJoCo cannot load the model: " + one_line(err.data()));
  if (err[0]) detail::logger().warn("{}: MuJoCo: {}", source, one_line(err.data()));
  return m;
}

std::string fmt3(const mjtNum* v) {
  std::ostringstream os;
  os.precision(6);
  os << '(' << v[0] << ", " << v[1] << ", " << v[2] << ')';
  return os.str();
}

std::string fmt_len(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

const char* joint_type_name(int t) {
  switch (t) {
    case mjJNT_FREE: return "free";
    case mjJNT_BALL: return "ball";
    case mjJNT_SLIDE: return "slide";
    case mjJNT_HINGE: return "hinge";
  }
  return "unknown";
}

}  // namespace

model model::from_file(const std::string& path) { return model(load(path.c_str(), nullptr, path), path); }

model model::from_text(const std::string& xml, const std::string& name) {
  // From memory: a virtual file system with one file (mjVFS is ~2 MB: not on the stack).
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* file = "armada-generated.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml.size())) != 0)
    throw input_error(name + ": MuJoCo's virtual file system refused the model text");
  const int i = mj_findFileVFS(vfs.get(), file);
  std::memcpy(vfs->filedata[i], xml.data(), xml.size());
  try {
    model m(load(file, vfs.get(), name), name);
    mj_deleteVFS(vfs.get());
    return m;
  } catch (...) {
    mj_deleteVFS(vfs.get());
    throw;
  }
}

model::model(model&& o) noexcept : m_(o.m_), source_(std::move(o.source_)) { o.m_ = nullptr; }
model& model::operator=(model&& o) noexcept {
  if (this != &o) {
    if (m_) mj_deleteModel(m_);
    m_ = o.m_;
    o.m_ = nullptr;
    source_ = std::move(o.source_);
  }
  return *this;
}
model::~model() {
  if (m_) mj_deleteModel(m_);
}

chain check_chain(const model& mm, const planar_arm& arm, double tol) {
  const mjModel* m = mm.get();
  const std::string& src = mm.source();
  auto named = [&](int type, const char* what, int id) {
    std::string out = what;
    if (const char* s = mj_id2name(m, type, id)) {
      out += " '";
      out += s;
      out += '\'';
    } else {
      out += " #";
      out += std::to_string(id);  // unnamed: its MuJoCo id
    }
    return out;
  };
  auto joint_name = [&](int j) { return named(mjOBJ_JOINT, "joint", j); };
  auto body_name = [&](int b) { return named(mjOBJ_BODY, "body", b); };
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] == mjJNT_FREE)
      throw input_error(src + ": " + body_name(m->jnt_bodyid[j]) + " is a free body (free " + joint_name(j) +
                        "): the plant must be one chain of hinge joints fixed to the world");
    if (m->jnt_type[j] != mjJNT_HINGE)
      throw input_error(src + ": " + joint_name(j) + " is a " + joint_type_name(m->jnt_type[j]) +
                        " joint: only hinge joints are allowed (a planar chain of revolute joints)");
  }
  for (int b = 1; b < m->nbody; ++b)
    if (m->body_jntnum[b] > 1)
      throw input_error(src + ": " + body_name(b) + " has " + std::to_string(m->body_jntnum[b]) +
                        " joints: each link of the chain has one hinge");
  // The chain: every jointed body's nearest jointed ancestor is the previous joint's body.
  chain c;
  int last_body = 0;  // the world
  for (int j = 0; j < m->njnt; ++j) {
    const int b = m->jnt_bodyid[j];
    int up = m->body_parentid[b];
    while (up != 0 && m->body_jntnum[up] == 0) up = m->body_parentid[up];
    if (up != last_body)
      throw input_error(src + ": " + joint_name(j) + " (in " + body_name(b) + ") does not continue the chain after " +
                        (last_body == 0 ? std::string("the world") : body_name(last_body)) +
                        ": the hinge joints must form one unbranched chain");
    last_body = b;
    c.joints.push_back(j);
    c.qpos.push_back(m->jnt_qposadr[j]);
    c.dofs.push_back(m->jnt_dofadr[j]);
  }
  const int n = arm.dof();
  if (static_cast<int>(c.joints.size()) != n)
    throw input_error(src + ": the model's hinge chain has " + std::to_string(c.joints.size()) + " joints, the follower has " +
                      std::to_string(n) + " links");
  const int tip = mj_name2id(m, mjOBJ_SITE, "end_effector");
  if (tip < 0)
    throw input_error(src + ": no site named 'end_effector' (it marks the tip, where the last link's length is measured)");
  // Kinematics at q = 0.
  mjData* d = mj_makeData(m);
  if (!d) throw input_error(src + ": MuJoCo could not allocate the model's data");
  std::unique_ptr<mjData, void (*)(mjData*)> guard(d, mj_deleteData);
  for (int i = 0; i < m->nq; ++i) d->qpos[i] = 0;
  mj_kinematics(m, d);
  const auto& L = arm.lengths();
  for (int a = 0; a < n; ++a) {
    const int j = c.joints[static_cast<std::size_t>(a)];
    const mjtNum* axis = d->xaxis + 3 * j;
    if (std::abs(axis[0]) > tol || std::abs(axis[1]) > tol || std::abs(axis[2] - 1.0) > tol)
      throw input_error(src + ": " + joint_name(j) + " turns about " + fmt3(axis) +
                        ", not +z (0, 0, 1): the task plane is MuJoCo's x-y plane");
    const mjtNum* from = d->xanchor + 3 * j;
    const mjtNum* to = a + 1 < n ? d->xanchor + 3 * c.joints[static_cast<std::size_t>(a) + 1] : d->site_xpos + 3 * tip;
    const mjtNum seg[3] = {to[0] - from[0], to[1] - from[1], to[2] - from[2]};
    const double len = std::sqrt(seg[0] * seg[0] + seg[1] * seg[1] + seg[2] * seg[2]);
    c.lengths.push_back(len);
    const std::string to_what = a + 1 < n ? joint_name(c.joints[static_cast<std::size_t>(a) + 1]) : std::string("site 'end_effector'");
    const double want = L[static_cast<std::size_t>(a)];
    if (std::abs(len - want) > tol)
      throw input_error(src + ": " + joint_name(j) + ": link " + std::to_string(a + 1) + " is " + fmt_len(len) +
                        " m long in the model (to " + to_what + " at q = 0) but " + fmt_len(want) +
                        " m in the scenario's links (tolerance " + fmt_len(tol) + " m)");
    if (std::abs(seg[0]) > tol || std::abs(seg[2]) > tol || seg[1] <= 0)
      throw input_error(src + ": " + joint_name(j) + ": at q = 0 link " + std::to_string(a + 1) + " points along " + fmt3(seg) +
                        ", not +y: joint angles are measured from the x2 axis (eq. 19), the arm lies along +y at q = 0");
  }
  return c;
}

}  // namespace armada::mujoco
