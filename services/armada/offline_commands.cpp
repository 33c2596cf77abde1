// The commands that need no DDS: validate, simulate, compare, sweep, mjcf, export, catalog,
// report.
#include <algorithm>
#include <charconv>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "armada/plants.hpp"
#include "armada/commands.hpp"
#include "armada/error.hpp"
#include "armada/out_dir.hpp"
#include "armada/replay.hpp"
#include "armada/services/catalog.hpp"
#include "armada/services/orchestrator.hpp"
#include "armada/services/service_main.hpp"
#include "cli.hpp"

namespace armada::cli {

namespace {

/// A comma-separated list of numbers given to `flag`.
std::vector<double> parse_list(const std::string& text, const char* flag) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) throw input_error(std::string(flag) + ": '" + item + "' is not a number (in '" + text + "')");
    v.push_back(x);
  }
  return v;
}

/// --seeds A-B.
std::pair<std::uint64_t, std::uint64_t> parse_seed_range(const std::string& seeds) {
  const auto dash = seeds.find('-');
  if (dash == std::string::npos) throw input_error("--seeds must look like A-B, got '" + seeds + "'");
  auto seed_of = [&seeds](const std::string& part) {
    std::uint64_t v = 0;
    const auto [p, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
    if (part.empty() || part[0] < '0' || part[0] > '9' || ec != std::errc() || p != part.data() + part.size())
      throw input_error("--seeds must look like A-B with A and B integers 0.." + std::to_string(UINT64_MAX) + ", got '" + seeds + "'");
    return v;
  };
  return {seed_of(seeds.substr(0, dash)), seed_of(seeds.substr(dash + 1))};
}

/// --shard I/N (0 <= I < N).
sweep_shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  auto part = [&](const std::string& p) {
    int v = -1;
    const auto [end, ec] = std::from_chars(p.data(), p.data() + p.size(), v);
    if (p.empty() || ec != std::errc() || end != p.data() + p.size()) v = -1;
    return v;
  };
  const int i = slash == std::string::npos ? -1 : part(text.substr(0, slash)), n = slash == std::string::npos ? -1 : part(text.substr(slash + 1));
  if (i < 0 || n < 1 || i >= n) throw input_error("--shard must look like I/N with integers 0 <= I < N, got '" + text + "'");
  return {i, n};
}

}  // namespace

/// --set PATH=VALUE (repeatable) on a command that reads a scenario.
void add_set_option(CLI::App* c, std::vector<std::string>& overrides) {
  c->add_option("--set", overrides,
                "Override a scenario key: PATH=VALUE, e.g. follower_defaults.controller.law=pd or followers[1].controller.law=pd "
                "(repeatable; docs/scenario-format.md)");
}

command add_validate(CLI::App& app) {
  struct state {
    std::string path;
    std::vector<std::string> overrides;
    bool check = false;
    double horizon = 2.0;
  };
  auto s = std::make_shared<state>();
  auto* c = app.add_subcommand("validate", "Check a scenario: graph, H, eigenvalues of PH + H^T P, spanning tree");
  c->add_option("scenario", s->path, "Scenario file (YAML)")->required();
  add_set_option(c, s->overrides);
  c->add_flag("--check-substep", s->check,
              "Also run --horizon seconds at the sub-step and at a quarter of it: the largest deviation per follower");
  c->add_option("--horizon", s->horizon, "Simulated time the sub-step check covers [s]")->check(svc::finite_positive(" [s]"))->capture_default_str();
  return {c, [s] { return validate_command(s->path, std::cout, s->overrides, s->check ? s->horizon : 0.0); }};
}

command add_simulate(CLI::App& app) {
  struct state {
    simulate_options sim;
    std::uint64_t seed = 0;
    CLI::Option* seed_opt = nullptr;
  };
  auto s = std::make_shared<state>();
  auto* c = app.add_subcommand("simulate", "Run a scenario in-process (the reference result)");
  c->add_option("scenario", s->sim.scenario_path, "Scenario file (YAML)")->required();
  c->add_option("--out", s->sim.out_dir, "Output folder for summary.json and trajectory.csv")->required();
  c->add_option("--duration", s->sim.duration, "Override time.duration [s]")->check(svc::finite_positive(" [s]"));
  s->seed_opt = c->add_option("--seed", s->seed, "Override the scenario's seed (changes the random initial values)")
                    ->check(svc::uint64_digits());
  c->add_flag("--force", s->sim.force, force_help);
  add_set_option(c, s->sim.overrides);
  c->add_flag("--check-substep", s->sim.check_substep,
              "Also run at a quarter of the sub-step: per follower the largest end-effector and joint deviation (the "
              "integration error accepted; summary.json substep_check)");
  c->add_option("--threads", s->sim.threads,
                "Threads that step the followers (default: 1 for a small network, below 80 followers x sub-steps per step, "
                "else the cores; the outputs are the same for any count)")
      ->check(CLI::PositiveNumber);
  return {c, [s] {
            if (*s->seed_opt) s->sim.seed = s->seed;
            return simulate_command(s->sim, std::cout);
          }};
}

command add_compare(CLI::App& app) {
  struct state {
    compare_options cmp;
    std::string seeds = "1-20", shard;
    std::vector<std::string> merge_shards;
    CLI::App* merge = nullptr;
  };
  auto s = std::make_shared<state>();
  auto* c = app.add_subcommand("compare", "Run scenarios over many seeds and print a Markdown table");
  // Required unless `compare merge` is given (checked below: CLI11 would require them of merge too).
  c->add_option("scenarios", s->cmp.scenario_paths, "Scenario files (YAML; required)");
  c->add_option("--seeds", s->seeds, "Seed range A-B")->capture_default_str();
  add_set_option(c, s->cmp.overrides);
  s->cmp.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  c->add_option("--jobs", s->cmp.jobs, "Runs in parallel (default: the cores; the table is the same for any count)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c->add_option("--variant", s->cmp.variants,
                "A column of the table: the scenarios with PATH=VALUE[;PATH=VALUE...] too, headed LABEL if it starts 'LABEL: ', "
                "e.g. 'composite: follower_defaults.controller.law=composite' (repeatable)");
  c->add_option("--shard", s->shard,
                "Run only shard I of N (0 <= I < N: the runs r with r mod N = I) and write --out DIR/compare-shard-I-of-N.json for "
                "'armada compare merge' instead of the table (docs/cluster.md)");
  c->add_option("--out", s->cmp.out_dir, "With --shard: the folder of the shard file");
  c->add_flag("--force", s->cmp.force, force_help);
  s->merge = c->add_subcommand("merge", "Print the table of a sharded compare from its shard files (docs/cluster.md)");
  s->merge->add_option("shards", s->merge_shards, "Shard files, or folders holding compare-shard-*.json (every shard of one compare)")
      ->required();
  return {c, [s] {
            if (*s->merge) return compare_merge_command(s->merge_shards, std::cout);
            if (s->cmp.scenario_paths.empty()) throw input_error("compare: a scenario file is required (armada compare --help)");
            if (!s->shard.empty()) s->cmp.shard = parse_shard(s->shard);
            if (!s->cmp.out_dir.empty() && !s->cmp.shard) throw input_error("compare: --out is the folder of a shard file: give --shard I/N too");
            std::tie(s->cmp.first_seed, s->cmp.last_seed) = parse_seed_range(s->seeds);
            return compare_command(s->cmp, std::cout);
          }};
}

command add_sweep(CLI::App& app) {
  struct state {
    sweep_options sw;
    std::string delays, losses, links = "neighbour", shard;
    bool dds = false;
    sweep_merge_options merge;
    CLI::App* merge_cmd = nullptr;
  };
  auto s = std::make_shared<state>();
  auto* c = app.add_subcommand("sweep", "Run a delay x loss grid of faults on every neighbour link, or those of --links (in-process)");
  // Required unless `sweep merge` is given (checked below: CLI11 would require them of merge too).
  c->add_option("scenario", s->sw.scenario_path, "Scenario file (YAML; required)");
  c->add_option("--delay", s->delays, "Delays [s], comma-separated, e.g. 0,0.01,0.05 (required)");
  c->add_option("--loss", s->losses, "Loss fractions, comma-separated, e.g. 0,0.1,0.3 (required)");
  c->add_option("--out", s->sw.out_dir, "Output folder (sweep.csv, sweep.html; with --shard the shard file; required)");
  c->add_option("--jobs", s->sw.jobs, "Runs in parallel")->check(CLI::PositiveNumber);
  c->add_option("--duration", s->sw.duration, "Override time.duration [s]")->check(svc::finite_positive(" [s]"));
  c->add_option("--links", s->links, "Which links the grid applies to: neighbour | plant | observer | all")
      ->check(CLI::IsMember({"neighbour", "plant", "observer", "all"}))
      ->capture_default_str();
  c->add_flag("--dds", s->dds, "Run each cell over DDS (armada run, lockstep), one after another");
  c->add_option("--shard", s->shard,
                "Run only shard I of N (0 <= I < N: the cells c with c mod N = I) and write sweep-shard-I-of-N.json for "
                "'armada sweep merge' (docs/cluster.md)");
  add_set_option(c, s->sw.overrides);
  c->add_flag("--force", s->sw.force, force_help);
  s->merge_cmd = c->add_subcommand("merge", "Merge the shard files of a sharded sweep into sweep.csv and sweep.html (docs/cluster.md)");
  s->merge_cmd->add_option("out", s->merge.out_dir, "Output folder (sweep.csv, sweep.html)")->required();
  s->merge_cmd->add_option("shards", s->merge.shards, "Shard files, or folders holding sweep-shard-*.json (every shard of one sweep)")
      ->required();
  s->merge_cmd->add_flag("--force", s->merge.force, force_help);
  return {c, [s] {
            if (*s->merge_cmd) return sweep_merge_command(s->merge, std::cout);
            for (const auto& [value, what] : {std::pair{&s->sw.scenario_path, "a scenario file"}, {&s->delays, "--delay"},
                                              {&s->losses, "--loss"}, {&s->sw.out_dir, "--out"}})
              if (value->empty()) throw input_error(std::string("sweep: ") + what + " is required (armada sweep --help)");
            sweep_options& sw = s->sw;
            if (s->dds)
              sw.dds_run = [&sw](const std::string& scenario_file, const std::string& out_dir) {
                svc::run_command_options ro;
                ro.scenario_path = scenario_file;
                ro.out_dir = out_dir;
                ro.mode = time_mode::lockstep;
                if (sw.duration > 0) ro.duration = sw.duration;
                ro.progress = false;
                ro.force = true;  // the sweep owns its cells' folders
                std::ostringstream log;
                const int rc = svc::run_command(ro, log);
                if (rc != code(exit_status::ok) && rc != code(exit_status::diverged)) std::cerr << log.str();
                return rc;
              };
            sw.links = parse_sweep_links(s->links, "--links");
            sw.delays = parse_list(s->delays, "--delay");
            sw.losses = parse_list(s->losses, "--loss");
            if (!s->shard.empty()) sw.shard = parse_shard(s->shard);
            return sweep_command(sw, std::cout);
          }};
}

command add_mjcf(CLI::App& app) {
  auto o = std::make_shared<mjcf_command_options>();
  auto* c = app.add_subcommand("mjcf", "Write the MuJoCo model (MJCF) generated for one follower of a scenario");
  c->add_option("scenario", o->scenario_path, "Scenario file (YAML)")->required();
  c->add_option("--follower", o->follower, "Follower id (1..N)")->required();
  c->add_option("--out", o->out_file, "The MJCF file to write")->required();
  return {c, [o] { return mjcf_command(*o, std::cout); }};
}

command add_export(CLI::App& app) {
  struct state {
    std::string recording, folder;
    bool force = false;
  };
  auto s = std::make_shared<state>();
  auto* c = app.add_subcommand("export", "Write one tidy CSV per topic of a recording (run.mcap)");
  c->add_option("recording", s->recording, "The run's MCAP file")->required()->check(CLI::ExistingFile);
  c->add_option("--csv", s->folder, "Output folder for the CSV files")->required();
  c->add_flag("--force", s->force, force_help);
  return {c, [s] { return export_command(s->recording, s->folder, std::cout, s->force); }};
}

command add_catalog(CLI::App& app) {
  struct state {
    std::string scenario;
    int followers = 0;
    bool json = false;
  };
  auto s = std::make_shared<state>();
  auto* c = app.add_subcommand("catalog", "Print the service catalog: every topic, who writes it, who reads it");
  c->add_option("scenario", s->scenario, "Scenario file (YAML)");
  c->add_option("--followers", s->followers, "Without a scenario: every topic any run of N followers may have")->check(CLI::Range(1, 1000));
  c->add_flag("--json", s->json, "JSON (services with inputs and outputs, topics with writers and readers)");
  return {c, [s] {
            if (s->scenario.empty() == (s->followers == 0)) throw input_error("catalog: give a scenario file or --followers N (one of them)");
            const svc::catalog cat = s->scenario.empty() ? svc::catalog::superset(s->followers) : svc::catalog(load_scenario(s->scenario, std::nullopt, plant_engines()));
            std::cout << (s->json ? cat.json() + "\n" : cat.markdown());
            return code(exit_status::ok);
          }};
}

command add_report(CLI::App& app) {
  auto s = std::make_shared<std::pair<std::string, std::string>>();  // recording, html
  auto* c = app.add_subcommand("report", "Write a self-contained HTML report (the paper's figures) of a recording");
  c->add_option("recording", s->first, "The run's MCAP file")->required()->check(CLI::ExistingFile);
  c->add_option("-o,--out", s->second, "The HTML file to write")->required();
  return {c, [s] { return report_command(s->first, s->second, std::cout); }};
}

}  // namespace armada::cli
