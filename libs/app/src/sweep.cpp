#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <mutex>
#include <ostream>
#include <sstream>
#include <thread>

#include "armada/plants.hpp"
#include "armada/commands.hpp"

#include "parallel.hpp"
#include "shards.hpp"
#include "sweep_table.hpp"
#include "armada/error.hpp"
#include "armada/exit_status.hpp"
#include "armada/out_dir.hpp"
#include "armada/recorder.hpp"
#include "armada/report/report.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

namespace armada {

namespace {

using detail::cell_result;

/// The scenario group of the swept links, and whether a link (by its name) is one of them.
const char* group_of(sweep_links l) {
  switch (l) {
    case sweep_links::neighbour: return "neighbours";
    case sweep_links::plant: return "plant";
    case sweep_links::observer: return "estimates";
    case sweep_links::all: return "all";
  }
  return "?";
}
link_selector::group selector_of(sweep_links l) {
  switch (l) {
    case sweep_links::neighbour: return link_selector::group::neighbours;
    case sweep_links::plant: return link_selector::group::plant;
    case sweep_links::observer: return link_selector::group::estimates;
    case sweep_links::all: return link_selector::group::all;
  }
  return link_selector::group::all;
}
bool is_neighbour_link(const std::string& name) { return !name.empty() && name[0] >= '0' && name[0] <= '9'; }
bool is_swept(sweep_links l, const std::string& name) {
  switch (l) {
    case sweep_links::neighbour: return is_neighbour_link(name);
    case sweep_links::plant: return name.rfind("joint->", 0) == 0 || name.rfind("torque->", 0) == 0;
    case sweep_links::observer: return name.rfind("estimate ", 0) == 0;
    case sweep_links::all: return true;
  }
  return false;
}
/// A run's link counts into the cell: the neighbour links and the swept ones.
void count_link(cell_result& res, sweep_links l, const std::string& name, std::uint64_t sent, std::uint64_t dropped) {
  if (is_neighbour_link(name)) {
    res.sent += sent;
    res.dropped += dropped;
  }
  if (is_swept(l, name)) {
    res.swept_sent += sent;
    res.swept_dropped += dropped;
  }
}

/// Background colour of a cell: log10 RMS from 1 mm (green) to 10 m (red); grey = diverged.
std::string cell_colour(const std::optional<double>& rms) {
  if (!rms) return "#9e9e9e";
  const double u = std::clamp((std::log10(std::max(*rms, 1e-12)) + 3.0) / 4.0, 0.0, 1.0);
  const int r = static_cast<int>(std::lround(40 + 200 * u)), g = static_cast<int>(std::lround(180 - 130 * u));
  std::ostringstream o;
  o << "rgb(" << r << "," << g << ",60)";
  return o.str();
}

std::string num(double v) {
  std::ostringstream o;
  o << std::setprecision(4) << v;
  return o.str();
}

/// The swept scenario, after checking the grid against it: bad input fails here, before any run.
scenario sweep_base(const sweep_options& o) {
  if (o.delays.empty() || o.losses.empty()) throw input_error("--delay and --loss need at least one value each");
  for (double d : o.delays)
    if (!(d >= 0) || !std::isfinite(d) || d > 9.2e9) throw input_error("--delay: delays are seconds >= 0, got " + num(d));
  for (double l : o.losses)
    if (!(l >= 0 && l <= 1)) throw input_error("--loss: losses are fractions in [0, 1], got " + num(l));
  if (o.jobs < 1) throw input_error("--jobs must be >= 1");
  scenario base = load_scenario(o.scenario_path, std::nullopt, plant_engines(), o.overrides);
  if (o.duration > 0) override_duration(base, o.duration);
  if (o.links == sweep_links::observer && (base.sim.followers.empty() || !base.sim.followers.front().observer))
    throw input_error("--links observer: " + o.scenario_path + " has no leader observer (controller.leader_observer): no estimates travel");
  {
    // The largest delay must fit the fault model's limits (armada/limits.hpp), as in a file.
    scenario worst = base;
    fault_rule r;
    r.links.which = selector_of(o.links);
    r.fault.delay = sim_duration::from_seconds(*std::max_element(o.delays.begin(), o.delays.end()));
    worst.sim.faults.rules.push_back(r);
    try {
      check_fault_limits(worst.sim);
    } catch (const input_error& e) {
      throw input_error(std::string("--delay: ") + e.what());
    }
  }
  return base;
}

/// One cell over DDS: the cell's scenario is the file with one more rule at the end of
/// faults.links (the same rule, with the same precedence, as in-process), and the result is
/// what the logger wrote to summary.json.
void run_dds_cell(const scenario& base, const sweep_options& o, cell_result& res) {
  const std::filesystem::path dir(o.out_dir);
  YAML::Node root = YAML::Load(base.text);
  YAML::Node rule;
  rule["links"] = group_of(o.links);
  rule["delay"] = res.delay;
  rule["loss"] = res.loss;
  root["faults"]["links"].push_back(rule);
  // The cell's file lives in another folder: relative model files and law plugins must
  // still be found.
  auto absolute_model = [&](YAML::Node follower) {
    auto absolute = [&](YAML::Node parent, const char* key) {
      if (!parent.IsMap() || !parent[key].IsScalar()) return;
      const std::filesystem::path m(parent[key].as<std::string>());
      if (m.is_relative())
        parent[key] = std::filesystem::absolute(std::filesystem::path(o.scenario_path).parent_path() / m).lexically_normal().string();
    };
    if (!follower.IsMap()) return;
    absolute(follower["plant"], "model");
    absolute(follower["controller"], "library");
  };
  absolute_model(root["follower_defaults"]);
  for (YAML::Node f : root["followers"]) absolute_model(f);
  const auto cell_dir = dir / "cells" / ("delay-" + num(res.delay) + "-loss-" + num(res.loss));
  std::filesystem::create_directories(cell_dir);
  const auto file = cell_dir / "scenario.yaml";
  {
    std::ofstream f(file);
    f << "# " << o.scenario_path << " with delay " << num(res.delay) << " s and loss " << num(res.loss)
      << " on the links '" << group_of(o.links) << "' (armada sweep --dds --links " << to_string(o.links) << ")\n"
      << YAML::Dump(root) << "\n";
    if (!f) throw std::runtime_error(file.string() + ": cannot write");
  }
  const int rc = o.dds_run(file.string(), cell_dir.string());
  // A cell whose follower diverged is a result of the sweep (its diverged column), not a failure.
  if (rc != code(exit_status::ok) && rc != code(exit_status::diverged))
    throw std::runtime_error("sweep --dds: the run of " + file.string() + " failed (exit " + std::to_string(rc) + ")");
  std::ifstream in(cell_dir / "summary.json");
  const auto doc = nlohmann::json::parse(in);
  for (const auto& f : doc.at("followers")) {
    const bool div = !f.at("diverged").is_boolean() || f.at("diverged").get<bool>();  // false or the time
    res.diverged.push_back(div);
    res.rms.push_back(div || f.at("rms_e_last10").is_null() ? std::nullopt
                                                            : std::optional<double>(f.at("rms_e_last10").get<double>()));
  }
  if (doc.contains("faults"))
    for (const auto& l : doc.at("faults").at("links"))
      count_link(res, o.links, l.at("link").get<std::string>(), l.at("sent").get<std::uint64_t>(), l.at("dropped").get<std::uint64_t>());
}

/// One cell in-process: the scenario with `delay` and `loss` on the swept links (one more
/// rule, after the scenario's own).
void run_in_process_cell(const scenario& base, const sweep_options& o, cell_result& res) {
  scenario sc = base;
  fault_rule r;
  r.links.which = selector_of(o.links);
  r.fault.delay = sim_duration::from_seconds(res.delay);
  r.fault.loss = res.loss;
  sc.sim.faults.rules.push_back(r);
  simulator sim(sc.sim);
  run_recorder rec(sc, "");
  sim.run(&rec);
  for (const auto& st : rec.statistics()) {
    res.diverged.push_back(st.diverged().has_value());
    res.rms.push_back(st.diverged() ? std::nullopt : std::optional<double>(st.rms_tail()));
  }
  for (const auto& [name, ls] : sim.link_statistics()) count_link(res, o.links, name, ls.sent, ls.dropped);
}

}  // namespace

namespace detail {

namespace {

void write_sweep_csv(const std::filesystem::path& dir, const detail::sweep_table& t) {
  const std::size_t N = t.followers;
  std::ofstream csv(dir / "sweep.csv");
  if (!csv) throw std::runtime_error((dir / "sweep.csv").string() + ": cannot open for writing");
  csv << "delay_s,loss,follower,rms_e_last10,diverged,neighbour_samples_sent,neighbour_samples_dropped,links,samples_sent,"
         "samples_dropped\n";
  for (const cell_result& c : t.cells)
    for (std::size_t i = 0; i < N; ++i) {
      csv << num(c.delay) << "," << num(c.loss) << "," << i + 1 << ",";
      if (c.rms[i]) {
        std::string v;
        append_number(v, *c.rms[i]);
        csv << v;
      }
      csv << "," << (c.diverged[i] ? 1 : 0) << "," << c.sent << "," << c.dropped << "," << to_string(t.links) << "," << c.swept_sent
          << "," << c.swept_dropped << "\n";
    }
}

void write_sweep_html(const std::filesystem::path& dir, const detail::sweep_table& t) {
  const std::size_t N = t.followers;
  const std::vector<cell_result>& cells = t.cells;
  std::ofstream html(dir / "sweep.html");
  if (!html) throw std::runtime_error((dir / "sweep.html").string() + ": cannot open for writing");
  html << "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>sweep: "
       << report::html_escape(t.scenario_name) << "</title><style>"
       << "body{font-family:sans-serif;margin:2em;color:#222}table{border-collapse:collapse;margin:0 2em 2em 0;display:inline-table}"
       << "td,th{border:1px solid #fff;padding:.4em .6em;text-align:center;font-size:.9em}td{color:#fff;min-width:4.5em}"
       << "caption{font-weight:bold;margin-bottom:.4em}</style></head><body>";
  html << "<h1>Delay × loss sweep: " << report::html_escape(t.scenario_name) << "</h1><p>"
       << report::html_escape(t.scenario_path) << "; " << (t.links == sweep_links::neighbour ? "every neighbour link"
                                                            : t.links == sweep_links::plant  ? "every joint-state and torque link"
                                                            : t.links == sweep_links::observer ? "every leader-estimate link"
                                                                                                : "every link")
       << " delayed and lossy (Bernoulli), " << (t.dds ? "over DDS (lockstep)" : "in-process") << ", "
       << cells.size() << " runs. Cell: RMS |e| over the last 10 s [m] (green 1 mm … red 10 m); grey ✕: diverged.</p>";
  // One table per follower, then one of the diverged followers: a row per delay, a column per
  // loss, `cell(c)` writes the cell of cells[c].
  auto grid = [&](const std::string& caption, const std::function<void(const cell_result&)>& cell) {
    html << "<table><caption>" << caption << "</caption><tr><th>delay [s] \\ loss</th>";
    for (double l : t.losses) html << "<th>" << num(l) << "</th>";
    html << "</tr>";
    std::size_t c = 0;
    for (double d : t.delays) {
      html << "<tr><th>" << num(d) << "</th>";
      for (std::size_t li = 0; li < t.losses.size(); ++li, ++c) cell(cells[c]);
      html << "</tr>";
    }
  };
  for (std::size_t i = 0; i < N; ++i) {
    grid("follower " + std::to_string(i + 1), [&](const cell_result& r) {
      html << "<td style=\"background:" << cell_colour(r.rms[i]) << "\">" << (r.rms[i] ? num(*r.rms[i]) : std::string("✕")) << "</td>";
    });
    html << "</table>";
  }
  grid("diverged followers", [&](const cell_result& r) {
    const auto k = static_cast<std::size_t>(std::count(r.diverged.begin(), r.diverged.end(), true));
    html << "<td style=\"background:" << (k == 0 ? "#2e7d32" : k == N ? "#b71c1c" : "#ef6c00") << "\">" << k << "/" << N << "</td>";
  });
  html << "</table></body></html>\n";
}

}  // namespace

void write_sweep_outputs(const std::filesystem::path& dir, const sweep_table& t) {
  write_sweep_csv(dir, t);
  write_sweep_html(dir, t);
}

std::string text_hash(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a, 64 bit
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  std::ostringstream o;
  o << std::hex << std::setw(16) << std::setfill('0') << h;
  return o.str();
}

const char* armada_version() { return ARMADA_VERSION; }

}  // namespace detail

sweep_links parse_sweep_links(const std::string& text, const std::string& what) {
  if (text == "neighbour") return sweep_links::neighbour;
  if (text == "plant") return sweep_links::plant;
  if (text == "observer") return sweep_links::observer;
  if (text == "all") return sweep_links::all;
  throw input_error(what + ": '" + text + "' is not a set of links (neighbour | plant | observer | all)");
}

const char* to_string(sweep_links l) {
  switch (l) {
    case sweep_links::neighbour: return "neighbour";
    case sweep_links::plant: return "plant";
    case sweep_links::observer: return "observer";
    case sweep_links::all: return "all";
  }
  return "?";
}

std::vector<std::size_t> shard_cells(std::size_t cells, const sweep_shard& shard) {
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count)
    throw input_error("--shard " + std::to_string(shard.index) + "/" + std::to_string(shard.count) + ": I/N needs 0 <= I < N");
  std::vector<std::size_t> mine;
  for (std::size_t c = static_cast<std::size_t>(shard.index); c < cells; c += static_cast<std::size_t>(shard.count)) mine.push_back(c);
  return mine;
}

std::string shard_file_name(const sweep_shard& shard) {
  return "sweep-shard-" + std::to_string(shard.index) + "-of-" + std::to_string(shard.count) + ".json";
}

int sweep_command(const sweep_options& o, std::ostream& out) {
  const scenario base = sweep_base(o);
  detail::sweep_table t{o.scenario_path, base.name, o.delays, o.losses, o.links, static_cast<bool>(o.dds_run), base.sim.followers.size(), {}};
  for (double d : o.delays)
    for (double l : o.losses) t.cells.push_back({d, l, {}, {}, 0, 0});
  std::vector<cell_result>& cells = t.cells;
  // A shard runs its share of the cells (shard_cells) and writes them to its shard file, so
  // that shards of one grid may share one folder; `armada sweep merge` writes the table.
  std::vector<std::size_t> mine;
  if (o.shard) {
    mine = shard_cells(cells.size(), *o.shard);
    const std::string file = shard_file_name(*o.shard);
    prepare_out_dir(o.out_dir, o.force, [&file](const std::string& name) { return name == file; });
  } else {
    for (std::size_t c = 0; c < cells.size(); ++c) mine.push_back(c);
    prepare_out_dir(o.out_dir, o.force, [](const std::string& name) { return name == "sweep.csv" || name == "sweep.html" || name == "cells"; });
  }

  // Each cell is one run of the scenario with `delay` and `loss` on the swept links. Cells
  // run on `jobs` threads (over DDS one after another: a DDS run is a dozen processes
  // already); each run is deterministic, so the table does not depend on jobs.
  for_each_run(
      mine.size(), o.dds_run ? 1 : o.jobs,
      [&](std::size_t k) {
        if (o.dds_run) run_dds_cell(base, o, cells[mine[k]]);
        else run_in_process_cell(base, o, cells[mine[k]]);
      },
      [&](std::size_t k, std::size_t done) {
        out << "cell " << done << "/" << mine.size() << (o.dds_run ? " (over DDS)" : "") << ": delay " << num(cells[mine[k]].delay)
            << " s, loss " << num(cells[mine[k]].loss) << "\n" << std::flush;
      });

  const std::filesystem::path dir(o.out_dir);
  if (o.shard) {
    const auto file = dir / shard_file_name(*o.shard);
    detail::write_shard_file(file.string(), detail::shard_json(t, detail::text_hash(base.text), o.duration, o.overrides, *o.shard, mine));
    out << "wrote " << file.string() << " (shard " << o.shard->index << "/" << o.shard->count << ": " << mine.size() << " of "
        << cells.size() << " cells)\n";
    return 0;
  }
  detail::write_sweep_outputs(dir, t);
  out << "wrote " << (dir / "sweep.csv").string() << " and " << (dir / "sweep.html").string() << "\n";
  return 0;
}

}  // namespace armada
