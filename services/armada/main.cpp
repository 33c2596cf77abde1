// armada: validate scenarios, run the paper's system (in-process or over DDS), read recordings.
#include <CLI/CLI.hpp>

#include <charconv>
#include <exception>
#include <filesystem>
#include <sstream>
#include <iostream>

#include "armada/commands.hpp"
#include "armada/replay.hpp"
#include "armada/services/catalog.hpp"
#include "armada/services/orchestrator.hpp"
#include "armada/services/service_main.hpp"
#include "armada/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"armada: co-simulation of networked adaptive manipulators"};
  app.require_subcommand(1);
  app.footer(armada::exit_status_help);

  std::string validate_path;
  auto* validate = app.add_subcommand("validate", "Check a scenario: graph, H, eigenvalues of PH + H^T P, spanning tree");
  validate->add_option("scenario", validate_path, "Scenario file (YAML)")->required();

  armada::simulate_options sim;
  auto* simulate = app.add_subcommand("simulate", "Run a scenario in-process (the reference result)");
  simulate->add_option("scenario", sim.scenario_path, "Scenario file (YAML)")->required();
  simulate->add_option("--out", sim.out_dir, "Output folder for summary.json and trajectory.csv")->required();
  simulate->add_option("--duration", sim.duration, "Override time.duration [s]")->check(armada::svc::finite_positive(" [s]"));
  std::uint64_t seed = 0;
  auto* seed_opt = simulate->add_option("--seed", seed, "Override the scenario's seed (changes the random initial values)")
                       ->check(armada::svc::uint64_digits());

  armada::compare_options cmp;
  std::string seeds = "1-20";
  auto* compare = app.add_subcommand("compare", "Run scenarios over many seeds and print a Markdown table");
  compare->add_option("scenarios", cmp.scenario_paths, "Scenario files (YAML)")->required();
  compare->add_option("--seeds", seeds, "Seed range A-B")->capture_default_str();

  // --live and friends, on run and launch alike (docs/live.md).
  auto add_live = [](CLI::App* c, armada::svc::run_command_options& r) {
    armada::svc::add_live_options(*c, r);
    c->add_flag("--live-unauthenticated", r.live_unauthenticated,
                "With DDS Security: allow --live on an address other than loopback (anyone who reaches it can watch)");
  };
  armada::svc::run_command_options run;
  auto* runc = app.add_subcommand("run", "Run a scenario with every service over DDS on this host (one process by default: --processes)");
  runc->add_option("scenario", run.scenario_path, "Scenario file (YAML)")->required();
  runc->add_option("--out", run.out_dir, "Output folder (summary.json, trajectory.csv, logs/)")->required();
  runc->add_option_function<std::string>(
          "--mode", [&run](const std::string& m) { run.mode = m == "lockstep" ? armada::time_mode::lockstep : armada::time_mode::realtime; },
          "lockstep | realtime (overrides time.mode)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  runc->add_option("--rtf", run.rtf, "Real-time factor for realtime mode")
      ->check(armada::svc::finite_in(armada::limits::min_realtime_factor, armada::limits::max_realtime_factor));
  runc->add_option("--duration", run.duration, "Override time.duration [s]")->check(armada::svc::finite_positive(" [s]"));
  runc->add_option("--seed", run.seed, "Override the scenario's seed")->check(armada::svc::uint64_digits());
  runc->add_option("--lease", run.lease, "DDS participant lease [s]")->check(CLI::PositiveNumber);
  runc->add_flag("!--no-progress", run.progress, "Do not print progress");
  runc->add_option_function<std::string>(
          "--processes", [&run](const std::string& v) { run.processes = armada::svc::parse_process_layout(v, "--processes"); },
          "single (default: every service in this process, fastest) | per-service (each its own process)")
      ->check(CLI::IsMember({"single", "per-service"}));
  runc->add_flag("--force", run.force, "Replace the outputs of an earlier run in --out (else a folder holding them is refused)");
  runc->add_flag("!--no-mcap", run.record, "Do not record run.mcap (and so no report.html)");
  bool with_report = true;
  runc->add_flag("!--no-report", with_report, "Do not write report.html from run.mcap at the end");
  runc->add_option("--dds-config", run.dds_config, "Cyclone DDS XML or file for every service (default: isolated loopback)");
  runc->add_option("--secure", run.secure_dir, "Run with DDS Security, files from deploy/security/make-certs.sh (overrides security.dir)")
      ->check(CLI::ExistingDirectory);
  add_live(runc, run);

  // armada launch: one host's services of a run across machines (scenario section hosts).
  armada::svc::launch_command_options launch;
  auto* launchc = app.add_subcommand("launch", "Start the services of one host of the scenario's hosts section (a run across machines)");
  launchc->add_option("scenario", launch.run.scenario_path, "Scenario file (YAML) with a hosts section")->required();
  launchc->add_option("--host", launch.host, "This machine's name in hosts")->required();
  launchc->add_option("--out", launch.run.out_dir, "Output folder (logs/, cyclonedds.xml; the logger's host: summary.json, trajectory.csv, run.mcap)")
      ->required();
  launchc->add_option("--run-id", launch.run_id, "Run id, the same on every host (default: derived from the scenario text and the overrides)")
      ->check(armada::svc::uint64_digits() & CLI::PositiveNumber);
  launchc->add_option("--domain", launch.domain, "DDS domain id (default: dds.domain, else 1 + run id % 99)")->check(CLI::Range(0, 232));
  launchc->add_option_function<std::string>(
          "--mode", [&launch](const std::string& m) { launch.run.mode = m == "lockstep" ? armada::time_mode::lockstep : armada::time_mode::realtime; },
          "lockstep | realtime (overrides time.mode; the same on every host)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  launchc->add_option("--rtf", launch.run.rtf, "Real-time factor for realtime mode")
      ->check(armada::svc::finite_in(armada::limits::min_realtime_factor, armada::limits::max_realtime_factor));
  launchc->add_option("--duration", launch.run.duration, "Override time.duration [s]")->check(armada::svc::finite_positive(" [s]"));
  launchc->add_option("--seed", launch.run.seed, "Override the scenario's seed")->check(armada::svc::uint64_digits());
  launchc->add_option("--lease", launch.run.lease, "DDS participant lease [s]")->check(CLI::PositiveNumber);
  launchc->add_option("--dds-config", launch.run.dds_config, "Your own Cyclone DDS XML or file (replaces the generated one)");
  launchc->add_option("--secure", launch.run.secure_dir, "DDS Security files (deploy/security/make-certs.sh; overrides security.dir)")
      ->check(CLI::ExistingDirectory);
  launchc->add_flag("!--no-progress", launch.run.progress, "Do not print progress");
  launchc->add_option_function<std::string>(
          "--processes", [&launch](const std::string& v) { launch.run.processes = armada::svc::parse_process_layout(v, "--processes"); },
          "single | per-service (default: the host's processes in the manifest, else single)")
      ->check(CLI::IsMember({"single", "per-service"}));
  launchc->add_flag("--force", launch.run.force, "Replace the outputs of an earlier run in --out (else a folder holding them is refused)");
  launchc->add_flag("!--no-mcap", launch.run.record, "Do not record run.mcap");
  add_live(launchc, launch.run);

  armada::sweep_options sw;
  std::string sweep_delays, sweep_losses;
  auto* sweepc = app.add_subcommand("sweep", "Run a delay x loss grid of faults on every neighbour link, or those of --links (in-process)");
  sweepc->add_option("scenario", sw.scenario_path, "Scenario file (YAML)")->required();
  sweepc->add_option("--delay", sweep_delays, "Delays [s], comma-separated, e.g. 0,0.01,0.05")->required();
  sweepc->add_option("--loss", sweep_losses, "Loss fractions, comma-separated, e.g. 0,0.1,0.3")->required();
  sweepc->add_option("--out", sw.out_dir, "Output folder (sweep.csv, sweep.html)")->required();
  sweepc->add_option("--jobs", sw.jobs, "Runs in parallel")->check(CLI::PositiveNumber);
  sweepc->add_option("--duration", sw.duration, "Override time.duration [s]")->check(armada::svc::finite_positive(" [s]"));
  std::string sweep_link_set = "neighbour";
  sweepc->add_option("--links", sweep_link_set, "Which links the grid applies to: neighbour | plant | observer | all")
      ->check(CLI::IsMember({"neighbour", "plant", "observer", "all"}))
      ->capture_default_str();
  bool sweep_dds = false;
  sweepc->add_flag("--dds", sweep_dds, "Run each cell over DDS (armada run, lockstep), one after another");

  armada::mjcf_command_options mjcf;
  auto* mjcfc = app.add_subcommand("mjcf", "Write the MuJoCo model (MJCF) generated for one follower of a scenario");
  mjcfc->add_option("scenario", mjcf.scenario_path, "Scenario file (YAML)")->required();
  mjcfc->add_option("--follower", mjcf.follower, "Follower id (1..N)")->required();
  mjcfc->add_option("--out", mjcf.out_file, "The MJCF file to write")->required();

  std::string export_mcap, export_dir;
  auto* exportc = app.add_subcommand("export", "Write one tidy CSV per topic of a recording (run.mcap)");
  exportc->add_option("recording", export_mcap, "The run's MCAP file")->required()->check(CLI::ExistingFile);
  exportc->add_option("--csv", export_dir, "Output folder for the CSV files")->required();

  std::string catalog_scenario;
  int catalog_followers = 0;
  bool catalog_json = false;
  auto* catalogc = app.add_subcommand("catalog", "Print the service catalog: every topic, who writes it, who reads it");
  catalogc->add_option("scenario", catalog_scenario, "Scenario file (YAML)");
  catalogc->add_option("--followers", catalog_followers, "Without a scenario: every topic any run of N followers may have")
      ->check(CLI::Range(1, 1000));
  catalogc->add_flag("--json", catalog_json, "JSON (services with inputs and outputs, topics with writers and readers)");

  std::string report_mcap, report_html;
  auto* reportc = app.add_subcommand("report", "Write a self-contained HTML report (the paper's figures) of a recording");
  reportc->add_option("recording", report_mcap, "The run's MCAP file")->required()->check(CLI::ExistingFile);
  reportc->add_option("-o,--out", report_html, "The HTML file to write")->required();

  if (const auto rc = armada::svc::parse_command_line(app, argc, argv)) return *rc;
  try {
    if (*validate) return armada::validate_command(validate_path, std::cout);
    if (*simulate) {
      if (*seed_opt) sim.seed = seed;
      return armada::simulate_command(sim, std::cout);
    }
    if (*runc) {
      const int rc = armada::svc::run_command(run, std::cout);
      const auto mcap = std::filesystem::path(run.out_dir) / "run.mcap";
      // Also after a failed run: the report shows what was recorded up to the failure.
      if (with_report && std::filesystem::exists(mcap)) {
        const auto html = std::filesystem::path(run.out_dir) / "report.html";
        try {
          const int report_rc = armada::report_command(mcap.string(), html.string(), std::cout);
          if (rc == 0 && report_rc != 0) return report_rc;
        } catch (const std::exception& e) {  // e.g. a full disk: the run's own exit code stays
          std::cerr << "armada: report.html not written: " << e.what() << "\n";
          std::error_code ec;
          std::filesystem::remove(html, ec);
          if (rc == 0) return 1;
        }
      }
      return rc;
    }
    if (*launchc) return armada::svc::launch_command(launch, std::cout);
    if (*catalogc) {
      if (catalog_scenario.empty() == (catalog_followers == 0))
        throw armada::input_error("catalog: give a scenario file or --followers N (one of them)");
      const armada::svc::catalog c = catalog_scenario.empty() ? armada::svc::catalog::superset(catalog_followers)
                                                              : armada::svc::catalog(armada::load_scenario(catalog_scenario));
      std::cout << (catalog_json ? c.json() + "\n" : c.markdown());
      return 0;
    }
    if (*exportc) return armada::export_command(export_mcap, export_dir, std::cout);
    if (*sweepc) {
      auto parse_list = [](const std::string& text, const char* flag) {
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
          if (used == 0 || used != item.size())
            throw armada::input_error(std::string(flag) + ": '" + item + "' is not a number (in '" + text + "')");
          v.push_back(x);
        }
        return v;
      };
      if (sweep_dds)
        sw.dds_run = [&sw](const std::string& scenario_file, const std::string& out_dir) {
          armada::svc::run_command_options ro;
          ro.scenario_path = scenario_file;
          ro.out_dir = out_dir;
          ro.mode = armada::time_mode::lockstep;
          if (sw.duration > 0) ro.duration = sw.duration;
          ro.progress = false;
          ro.force = true;  // the sweep owns its cells' folders
          std::ostringstream log;
          const int rc = armada::svc::run_command(ro, log);
          if (rc != armada::code(armada::exit_status::ok) && rc != armada::code(armada::exit_status::diverged))
            std::cerr << log.str();
          return rc;
        };
      sw.links = armada::parse_sweep_links(sweep_link_set, "--links");
      sw.delays = parse_list(sweep_delays, "--delay");
      sw.losses = parse_list(sweep_losses, "--loss");
      return armada::sweep_command(sw, std::cout);
    }
    if (*reportc) return armada::report_command(report_mcap, report_html, std::cout);
    if (*mjcfc) return armada::mjcf_command(mjcf, std::cout);
    if (*compare) {
      const auto dash = seeds.find('-');
      if (dash == std::string::npos) throw armada::input_error("--seeds must look like A-B, got '" + seeds + "'");
      auto seed_of = [&seeds](const std::string& part) {
        std::uint64_t v = 0;
        const auto [p, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
        if (part.empty() || part[0] < '0' || part[0] > '9' || ec != std::errc() || p != part.data() + part.size())
          throw armada::input_error("--seeds must look like A-B with A and B integers 0.." + std::to_string(UINT64_MAX) + ", got '" + seeds + "'");
        return v;
      };
      cmp.first_seed = seed_of(seeds.substr(0, dash));
      cmp.last_seed = seed_of(seeds.substr(dash + 1));
      return armada::compare_command(cmp, std::cout);
    }
  } catch (const std::exception& e) {
    std::cerr << "armada: error: " << e.what() << "\n";
    return armada::svc::exit_status_of(e);
  }
  return armada::code(armada::exit_status::failed);
}
