// The scenario's followers: each arm, its controller, its plant engine, its initial state.
#include <yaml-cpp/yaml.h>

#include <algorithm>

#include "armada/plant_registry.hpp"
#include "armada/rng.hpp"
#include "sections.hpp"

namespace armada::scenario_parse {

/// Reads a value that is given explicitly or drawn: a list, {uniform: [lo, hi]}.
Eigen::VectorXd parse_initial_vector(const field& f, Eigen::Index n, std::uint64_t seed) {
  if (f.is_seq()) return f.as_vector(n);
  if (f.is_map()) {
    f.allow_keys({"uniform"});
    const Eigen::VectorXd r = f["uniform"].as_vector(2);
    if (!(r[0] < r[1])) f["uniform"].fail_value("must be [low, high] with low < high");
    if (!std::isfinite(r[1] - r[0])) f["uniform"].fail_value("is too wide: high - low overflows");
    rng g(seed);
    Eigen::VectorXd v(n);
    for (Eigen::Index k = 0; k < n; ++k) v[k] = g.uniform(r[0], r[1]);
    return v;
  }
  f.fail_value("must be a list of numbers or {uniform: [low, high]}");
}

subtask_config parse_subtask(const field& f, Eigen::Index n) {
  f.allow_keys({"type", "K", "offset", "gain", "center"});
  subtask_config s;
  s.type = static_cast<subtask_config::kind>(f["type"].as_choice({"none", "paper_eq22", "linear", "joint_centering"}));
  auto forbid = [&](std::initializer_list<const char*> keys) {
    for (const char* k : keys)
      if (f.has(k)) f[k].fail(std::string("not used by subtask type ") + f["type"].as_string());
  };
  switch (s.type) {
    case subtask_config::kind::none:
    case subtask_config::kind::paper_eq22: forbid({"K", "offset", "gain", "center"}); break;
    case subtask_config::kind::linear:
      forbid({"gain", "center"});
      s.K = f["K"].as_matrix(static_cast<std::size_t>(limits::max_joints));
      if (auto o = f.optional("offset")) s.offset = o->as_vector(n);
      break;
    case subtask_config::kind::joint_centering:
      forbid({"K", "offset"});
      s.gain = f["gain"].as_nonnegative();
      if (auto c = f.optional("center")) s.center = c->as_vector(n);
      break;
  }
  return s;
}

/// 1/gamma, refused unless both are finite normal numbers (a subnormal gamma's inverse
/// overflows).
double inverse_gain(const field& f, double gamma) {
  const double inv = 1.0 / gamma;
  if (!(gamma >= std::numeric_limits<double>::min()) || !std::isfinite(inv) || !(inv >= std::numeric_limits<double>::min()))
    f.fail_value("must be a normal number in [" + num(std::numeric_limits<double>::min()) + ", " +
                 num(1.0 / std::numeric_limits<double>::min()) + "] (the law uses 1/gamma)");
  return inv;
}

/// `reach`: the arm's sum of link lengths [m], which bounds sigma(J) and so the damping.
/// controller.pd: {kp, kd, joint_damping, gravity_compensation, torque_limit} (law: pd).
pd_config parse_pd(const field& f, double kp) {
  f.allow_keys({"kp", "kd", "joint_damping", "gravity_compensation", "torque_limit"});
  pd_config c;
  c.kp = kp;
  if (auto v = f.optional("kp")) c.kp = v->as_nonnegative();
  if (auto v = f.optional("kd")) c.kd = v->as_nonnegative();
  if (auto v = f.optional("joint_damping")) c.joint_damping = v->as_nonnegative();
  if (auto v = f.optional("gravity_compensation")) c.gravity_compensation = v->as_bool();
  if (auto v = f.optional("torque_limit")) c.torque_limit = v->as_positive();
  return c;
}

/// controller.composite: {gain, filter, start_after} (law: composite).
composite_config parse_composite(const field& f) {
  f.allow_keys({"gain", "filter", "start_after"});
  composite_config c;
  if (auto v = f.optional("gain")) c.gain = v->as_nonnegative();
  if (auto v = f.optional("filter")) c.filter = v->as_positive();
  if (auto v = f.optional("start_after")) c.start_after = v->as_nonnegative();
  return c;
}

/// controller.law: paper (the default) | pd | composite. Each law's keys only with it (the
/// composite law takes the paper's too), where the follower writes them (another law's
/// keys in follower_defaults are the other followers').
law_kind parse_law(const field& f) {
  const law_kind law =
      f.has("law") ? static_cast<law_kind>(f["law"].as_choice({"paper", "pd", "composite", "plugin"})) : law_kind::paper;
  if (law == law_kind::pd || law == law_kind::plugin) {
    const char* takes = law == law_kind::pd ? "law pd takes controller.pd: {kp, kd, joint_damping, gravity_compensation, torque_limit}"
                                            : "law plugin takes controller.library and controller.config";
    for (const char* k : {"variant", "gamma", "adapt", "ks", "damping", "singular_threshold", "torque_limit", "subtask"})
      if (f.has_own(k)) f[k].fail(std::string("is a key of law: paper (") + takes + ")");
  }
  if (law != law_kind::pd && f.has_own("pd")) f["pd"].fail("is a key of law: pd");
  if (law != law_kind::composite && f.has_own("composite")) f["composite"].fail("is a key of law: composite");
  if (law != law_kind::plugin)
    for (const char* k : {"library", "config"})
      if (f.has_own(k)) f[k].fail("is a key of law: plugin");
  return law;
}

/// A file a scenario names (`plant.model`, `controller.library`): as given if absolute, else
/// in the scenario file's folder.
std::string beside_scenario(const field& f, const std::filesystem::path& given) {
  return (given.is_absolute() ? given : (std::filesystem::path(f.file()).parent_path() / given).lexically_normal()).string();
}

/// controller: {law: plugin, library: FILE.so, config: {...}} (a relative library path is
/// resolved against the scenario file's folder; config goes to the plugin as YAML text).
plugin_config parse_plugin(const field& f) {
  plugin_config p;
  const field lib = f["library"];
  const std::filesystem::path given(lib.as_string());
  if (given.empty()) lib.fail_value("must be a shared library's file name");
  p.library = beside_scenario(lib, given);
  if (auto c = f.optional("config")) {
    if (!c->is_map()) c->fail_value("must be a mapping (the plugin's own keys)");
    YAML::Node n = YAML::Clone(c->node());
    n.SetStyle(YAML::EmitterStyle::Block);  // one "key: value" per line, however it was written
    YAML::Emitter out;
    out << n;
    p.config = out.c_str();
  }
  return p;
}

controller_config parse_controller(const field& f, Eigen::Index n, int np, double kp, double reach) {
  f.allow_keys({"law", "pd", "composite", "library", "config", "variant", "gamma", "adapt", "ks", "damping", "singular_threshold", "torque_limit", "subtask",
                "leader_observer"});
  controller_config c;
  if (const law_kind law = parse_law(f); law == law_kind::pd || law == law_kind::plugin) return c;
  c.kp = kp;
  c.term = static_cast<torque_term>(f["variant"].as_choice({"paper", "local", "none"}));
  if (auto g = f.optional("gamma")) {
    if (g->is_seq()) {
      const Eigen::VectorXd v = g->as_vector(np);
      if ((v.array() <= 0.0).any()) g->fail_value("entries must be > 0");
      c.adaptation_gain.resize(np);
      for (int k = 0; k < np; ++k) c.adaptation_gain[k] = inverse_gain(g->at(static_cast<std::size_t>(k)), v[k]);
    } else {
      c.adaptation_gain = Eigen::VectorXd::Constant(np, inverse_gain(*g, g->as_positive()));
    }
  }
  if (auto a = f.optional("adapt")) c.adapt = a->as_bool();
  if (auto v = f.optional("ks")) c.ks = v->as_nonnegative();
  // Both are lengths compared with sigma(J) <= the arm's reach: beyond it the law would
  // only see lambda (J^+ ~ J^T / lambda^2 -> 0).
  const std::string reach_text = "at most the arm's reach, the sum of its link lengths";
  if (auto v = f.optional("damping")) c.damping = v->as_in_range(0.0, reach, reach_text);
  if (auto v = f.optional("singular_threshold")) c.singular_threshold = v->as_in_range(0.0, reach, reach_text);
  if (auto v = f.optional("torque_limit")) c.torque_limit = v->as_positive();
  if (auto s = f.optional("subtask")) {
    c.subtask = parse_subtask(*s, n);
    with_field(*s, [&] { return make_subtask(c.subtask, static_cast<int>(n)); });
  }
  return c;
}

/// controller.leader_observer: {gain: MU, initial: zeros | own_position | [v_1 .. v_q]}. The checks that
/// need the whole scenario (every follower or none, the leader's exosystem, no faults, the
/// gain condition) are in validate_leader_observer, run once every follower is read.
observer_gains parse_leader_observer(const field& f) {
  f.allow_keys({"gain", "initial"});
  observer_gains g;
  g.mu = f["gain"].as_positive();
  if (auto in = f.optional("initial")) {
    if (in->is_scalar() && in->node().Scalar() == "zeros") return g;
    if (in->is_scalar() && in->node().Scalar() == "own_position") {
      g.start_at_own_position = true;
      return g;
    }
    if (in->is_scalar()) in->fail_value("must be zeros, own_position or a list of numbers");
    const Eigen::VectorXd v = in->as_vector();
    if (v.size() > max_exo_states) in->fail_value("has more entries than an exosystem state (" + std::to_string(max_exo_states) + ")");
    g.initial = v;
  }
  return g;
}

namespace {

std::string joined(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (const auto& x : v) {
    if (!out.empty()) out.append(sep);
    out.append(x);
  }
  return out;
}

/// "the builtin engine integrates with RK4 only (Euler and implicit need engine: mujoco)".
std::string integrator_refusal(const plant_engine_entry& engine, const std::vector<plant_integrator>& all, const plant_registry& engines) {
  std::vector<std::string> has, lacks;
  for (plant_integrator x : all) {
    const bool offered = std::find(engine.integrators.begin(), engine.integrators.end(), x) != engine.integrators.end();
    (offered ? has : lacks).emplace_back(to_string(x));
  }
  std::vector<std::string> others;
  for (const auto& e : engines.entries())
    if (e.name != engine.name && e.integrators.size() > engine.integrators.size()) others.push_back(e.name);
  std::string msg = "the ";
  msg.append(engine.name).append(" engine integrates with ").append(joined(has, ", ")).append(" only");
  if (!others.empty()) msg.append(" (").append(joined(lacks, " and ")).append(" need engine: ").append(joined(others, " or ")).append(")");
  return msg;
}

/// The engines that take a model file ("mujoco"), or a note that none does.
std::string model_engines(const plant_registry& engines) {
  std::vector<std::string> v;
  for (const auto& e : engines.entries())
    if (e.takes_model) v.push_back(e.name);
  return v.empty() ? std::string("(none in this program)") : joined(v, " or ");
}

}  // namespace

/// plant: {engine: NAME, model: FILE.xml, integrator: RK4 | Euler | implicit}, by the
/// rules of the engines the parser is given (armada/plant_registry.hpp). A relative model
/// path is resolved against the scenario file's folder. The model itself is checked
/// against the follower's arm by the engine's check once it is read.
plant_spec parse_plant(const field& f, const plant_registry& engines) {
  f.allow_keys({"engine", "model", "integrator"});
  plant_spec p;
  const plant_engine_entry* engine = engines.find(plant_engine_kind::builtin);
  if (auto e = f.optional("engine")) {
    std::vector<std::string> names;
    for (const auto& x : engines.entries()) names.push_back(x.name);
    const std::string& name = names[e->as_choice(names)];
    engine = engines.find(name);
    p.engine = engine->kind;
  }
  if (!engine) f.fail("this program has no builtin plant engine; name one of: " + engines.names());
  if (auto i = f.optional("integrator")) {
    const std::vector<plant_integrator> all = {plant_integrator::rk4, plant_integrator::euler, plant_integrator::implicit};
    std::vector<std::string> spellings;
    for (plant_integrator x : all) spellings.emplace_back(to_string(x));
    p.integrator = all[i->as_choice(spellings)];
    const auto& offered = engine->integrators;
    if (std::find(offered.begin(), offered.end(), p.integrator) == offered.end())
      i->fail_value(integrator_refusal(*engine, all, engines));
  }
  if (auto m = f.optional("model")) {
    if (!engine->takes_model) m->fail("a model file needs engine: " + model_engines(engines));
    const std::filesystem::path given(m->as_string());
    if (given.empty()) m->fail_value("must be an MJCF file name");
    p.model = beside_scenario(*m, given);
  }
  return p;
}

follower_setup parse_follower(const field& f, std::uint64_t seed, const Eigen::Vector2d& gravity, double kp, int expected_id,
                              const plant_registry& engines) {
  f.allow_keys({"id", "links", "friction", "controller", "initial", "missing_data", "missing_torque", "plant"});
  follower_setup s;
  const field idf = f["id"];
  const std::int64_t id = idf.as_int();
  if (id != expected_id)
    idf.fail_value("followers must be listed in order with ids 1..N; expected " + std::to_string(expected_id));
  s.id = static_cast<int>(id);
  const field links = f["links"];
  if (!links.is_seq() || links.size() < 2) links.fail_value("must be a list of at least 2 links");
  if (links.size() > static_cast<std::size_t>(limits::max_joints))
    links.fail("follower " + std::to_string(id) + " has " + std::to_string(links.size()) + " links; at most " +
               std::to_string(limits::max_joints) + " (max_joints) are supported");
  double reach = 0.0;
  for (std::size_t a = 0; a < links.size(); ++a) {
    const field L = links.at(a);
    L.allow_keys({"mass", "length", "com", "inertia"});
    link_params p;
    p.mass = L["mass"].as_positive();
    if (p.mass > limits::max_link_mass) L["mass"].fail_value("must be at most " + num(limits::max_link_mass) + " kg");
    p.length = L["length"].as_positive();
    if (p.length > limits::max_link_length) L["length"].fail_value("must be at most " + num(limits::max_link_length) + " m");
    p.com = L.has("com") ? L["com"].as_in_range(0.0, p.length, "the centre of mass lies on the link: 0 <= com <= length")
                         : 0.5 * p.length;
    const field in = L["inertia"];
    if (in.is_scalar() && in.node().Scalar() == "uniform_rod") p.inertia = p.mass * p.length * p.length / 12.0;
    else p.inertia = in.as_in_range(0.0, limits::max_link_inertia, "kg m^2 about the centre of mass");
    s.arm.links.push_back(p);
    reach += p.length;
  }
  const auto n = static_cast<Eigen::Index>(s.arm.links.size());
  const field frf = f["friction"];
  const Eigen::VectorXd fr = frf.as_vector(n);
  if ((fr.array() < 0.0).any()) frf.fail_value("entries must be >= 0");
  for (Eigen::Index k = 0; k < n; ++k)
    frf.at(static_cast<std::size_t>(k)).as_in_range(0.0, limits::max_friction, "viscous friction, N m s/rad");
  s.arm.friction.assign(fr.data(), fr.data() + fr.size());

  const planar_arm model(link_lengths(s.arm), gravity);
  const Eigen::VectorXd theta = with_field(links, [&] { return model.theta(s.arm); });
  if (!theta.allFinite()) links.fail("the arm's dynamic parameters overflow (mass, length, inertia or gravity too large)");
  if (auto pl = f.optional("plant")) {
    s.plant = parse_plant(*pl, engines);
    const plant_engine_entry* engine = engines.find(s.plant.engine);
    if (engine && engine->check) with_field(pl->has("model") ? (*pl)["model"] : *pl, [&] { engine->check(s, model); });
  }
  s.controller = parse_controller(f["controller"], n, model.num_params(), kp, reach);
  s.law = parse_law(f["controller"]);
  if (s.law == law_kind::composite)
    if (auto c = f["controller"].optional("composite")) s.composite = parse_composite(*c);
  if (s.law == law_kind::pd) {
    s.pd = pd_config{};
    s.pd.kp = kp;
    if (auto pd = f["controller"].optional("pd")) s.pd = parse_pd(*pd, kp);
  }
  if (auto o = f["controller"].optional("leader_observer")) s.observer = parse_leader_observer(*o);

  const field init = f["initial"];
  init.allow_keys({"q", "qd", "theta_hat"});
  const auto uid = static_cast<std::uint64_t>(id);
  s.q0 = parse_initial_vector(init["q"], n, stream_seed(seed, uid, 1));
  s.qd0 = parse_initial_vector(init["qd"], n, stream_seed(seed, uid, 2));
  const field th = init["theta_hat"];
  if (th.is_scalar() && th.node().Scalar() == "true_parameters") s.theta_hat0 = theta;
  else s.theta_hat0 = parse_initial_vector(th, model.num_params(), stream_seed(seed, uid, 3));
  auto missing = [](const field& m) {
    m.allow_keys({"policy", "max_age"});
    missing_data d;
    d.policy = static_cast<missing_policy>(m["policy"].as_choice({"hold", "age_limit", "drop"}));
    if (d.policy == missing_policy::age_limit) d.max_age = m["max_age"].as_duration();
    else if (m.has("max_age")) m["max_age"].fail("only with policy: age_limit");
    return d;
  };
  if (auto m = f.optional("missing_data")) s.missing = missing(*m);
  if (auto m = f.optional("missing_torque")) s.missing_torque = missing(*m);
  if (s.law == law_kind::plugin) {
    const field c = f["controller"];
    s.plugin = parse_plugin(c);
    // The library loads, is of this ABI and accepts its config for this arm (where this
    // program loads plugins; replay's rules-only parse does not).
    if (const auto& check = engines.law_plugins().check) with_field(c["library"], [&] { check(s, model); });
  }
  return s;
}

}  // namespace armada::scenario_parse
