// `armada compare`: scenarios (and variants) over seeds, a Markdown table of the RMS
// tracking errors. Sharded (--shard I/N) it runs a share of the runs into a shard file;
// `armada compare merge` prints the table from the shards through the same code.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <ostream>
#include <sstream>

#include "armada/commands.hpp"
#include "armada/error.hpp"
#include "armada/out_dir.hpp"
#include "armada/plants.hpp"
#include "armada/recorder.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "parallel.hpp"
#include "shards.hpp"
#include "sweep_table.hpp"

namespace armada {

namespace {

using nlohmann::json;

/// One scenario (with overrides) over the seeds: per follower its RMS values of the runs
/// that did not diverge (sorted) and its count of diverged runs.
struct seed_study {
  std::string name;
  std::vector<std::vector<double>> rms;
  std::vector<int> diverged;
};

/// One run of a study: a scenario's path, its overrides and a seed; what it measured.
struct seed_run {
  const std::string* path;
  const std::vector<std::string>* overrides;
  std::uint64_t seed;
  std::string name;
  std::vector<std::optional<double>> rms;  // per follower; none: diverged
};

/// "[LABEL: ]PATH=VALUE;PATH=VALUE" -> its label (the text itself without one) and overrides.
std::pair<std::string, std::vector<std::string>> parse_variant(const std::string& variant) {
  const std::size_t eq = variant.find('='), colon = variant.find(": ");
  const bool labelled = colon != std::string::npos && colon < eq && colon > 0;
  const std::string label = labelled ? variant.substr(0, colon) : variant;
  std::vector<std::string> v;
  std::stringstream ss(labelled ? variant.substr(colon + 2) : variant);
  for (std::string item; std::getline(ss, item, ';');)
    if (!item.empty()) v.push_back(item);
  if (v.empty()) throw input_error("--variant '" + variant + "': expected [LABEL: ]PATH=VALUE[;PATH=VALUE...]");
  return {label, v};
}

/// What a compare runs: an override set per column (o.overrides alone without variants),
/// the variants' labels, and the studies, scenario-major.
struct compare_plan {
  std::vector<std::vector<std::string>> sets;
  std::vector<std::string> labels;
  std::vector<std::pair<const std::string*, const std::vector<std::string>*>> studies;
};

/// `check`: every variant is loaded before the first run (a typo in the last one costs nothing).
compare_plan plan_of(const compare_options& o, bool check) {
  compare_plan p;
  if (o.variants.empty()) p.sets.push_back(o.overrides);
  for (const std::string& v : o.variants) {
    std::vector<std::string> all = o.overrides;
    auto [label, mine] = parse_variant(v);
    p.labels.push_back(std::move(label));
    for (std::string& x : mine) all.push_back(std::move(x));
    if (check)
      for (const std::string& path : o.scenario_paths) static_cast<void>(load_scenario(path, o.first_seed, plant_engines(), all));
    p.sets.push_back(std::move(all));
  }
  for (const std::string& path : o.scenario_paths)
    for (const auto& all : p.sets) p.studies.emplace_back(&path, &all);
  return p;
}

std::vector<seed_run> runs_of(const compare_plan& p, const compare_options& o) {
  std::vector<seed_run> runs;
  for (const auto& [path, sets] : p.studies)
    for (std::uint64_t s = o.first_seed; s <= o.last_seed; ++s) runs.push_back({path, sets, s, {}, {}});
  return runs;
}

/// The runs `mine` on o.jobs threads, each result in its own slot. Progress on stderr when
/// it is a terminal.
void execute(std::vector<seed_run>& runs, const std::vector<std::size_t>& mine, int jobs) {
  const bool tty = ::isatty(2) != 0;
  for_each_run(
      mine.size(), jobs,
      [&](std::size_t i) {
        seed_run& r = runs[mine[i]];
        scenario sc = load_scenario(*r.path, r.seed, plant_engines(), *r.overrides);
        r.name = sc.name;
        simulator sim(sc.sim);
        run_recorder rec(sc, "");
        sim.run(&rec);
        for (const auto& st : rec.statistics()) r.rms.push_back(st.diverged() ? std::nullopt : std::optional<double>(st.rms_tail()));
      },
      [&](std::size_t, std::size_t done) {
        if (tty) std::cerr << "\rrun " << done << "/" << mine.size() << (done == mine.size() ? "\n" : "") << std::flush;
      });
}

/// The studies, in the order given, from every run: they do not depend on the job count
/// nor on the shards the runs came from.
std::vector<seed_study> studies_of(const std::vector<seed_run>& runs, std::size_t studies, std::uint64_t seeds) {
  std::vector<seed_study> out(studies);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    seed_study& st = out[k / seeds];
    const seed_run& r = runs[k];
    st.name = r.name;
    st.rms.resize(std::max(st.rms.size(), r.rms.size()));
    st.diverged.resize(st.rms.size());
    for (std::size_t i = 0; i < r.rms.size(); ++i) {
      if (r.rms[i]) st.rms[i].push_back(*r.rms[i]);
      else ++st.diverged[i];
    }
  }
  for (seed_study& st : out)
    for (auto& v : st.rms) std::sort(v.begin(), v.end());
  return out;
}

/// The median and the worst of sorted values ("-" for none).
std::pair<std::string, std::string> median_worst(const std::vector<double>& v) {
  if (v.empty()) return {"-", "-"};
  std::ostringstream med, worst;
  med << std::setprecision(3);
  worst << std::setprecision(3);
  const std::size_t h = v.size() / 2;
  med << (v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]));
  worst << v.back();
  return {med.str(), worst.str()};
}

void print_table(std::ostream& out, const compare_options& o, const compare_plan& p, const std::vector<seed_study>& all_studies) {
  const std::uint64_t runs = o.last_seed - o.first_seed + 1;
  if (o.variants.empty()) {
    out << "| scenario | follower | median RMS \\|e\\| last 10 s [m] | worst [m] | diverged runs |\n";
    out << "|---|---|---|---|---|\n";
    for (const seed_study& st : all_studies) {
      for (std::size_t i = 0; i < st.rms.size(); ++i) {
        const auto [med, worst] = median_worst(st.rms[i]);
        out << "| " << st.name << " | " << i + 1 << " | " << med << " | " << worst << " | " << st.diverged[i] << "/" << runs << " |\n";
      }
    }
  } else {
    out << "| scenario | follower |";
    for (const std::string& v : p.labels) out << " " << v << " |";
    out << "\n|---|---|";
    for (std::size_t k = 0; k < o.variants.size(); ++k) out << "---|";
    out << "\n";
    for (std::size_t q = 0; q < o.scenario_paths.size(); ++q) {
      const std::vector<seed_study> cols(all_studies.begin() + static_cast<std::ptrdiff_t>(q * p.sets.size()),
                                         all_studies.begin() + static_cast<std::ptrdiff_t>((q + 1) * p.sets.size()));
      for (std::size_t i = 0; i < cols.front().rms.size(); ++i) {
        out << "| " << cols.front().name << " | " << i + 1 << " |";
        for (const seed_study& st : cols) {
          if (i >= st.rms.size()) {  // (a variant with fewer followers)
            out << " - |";
            continue;
          }
          const auto [med, worst] = median_worst(st.rms[i]);
          out << " " << med << " / " << worst << ", " << st.diverged[i] << "/" << runs << " diverged |";
        }
        out << "\n";
      }
    }
    out << "\ncells: median / worst RMS |e| over the last 10 s [m] of the runs that did not diverge, and the diverged runs\n";
  }
  out << "\nseeds " << o.first_seed << "-" << o.last_seed << "; median and worst over the runs that did not diverge\n";
}

const detail::shard_kind& compare_kind() {
  using detail::field;
  static const detail::shard_kind kind{
      "compare-shard-",
      "armada_compare_shard",
      "armada compare --shard I/N",
      "runs",
      "run",
      {{"study.scenarios", "scenarios"},
       {"study.hashes", "scenarios (their text after --set and --variant)"},
       {"study.seeds", "seeds (--seeds)"},
       {"study.overrides", "--set"},
       {"study.variants", "variants (--variant)"}},
      [](const detail::shard_doc& s) {
        for (const char* key : {"study.scenarios", "study.hashes", "study.seeds", "study.overrides", "study.variants"})
          field(s, key, &json::is_array, "an array");
        for (const char* key : {"scenarios", "overrides", "variants"})
          for (const json& v : s.doc["study"][key])
            if (!v.is_string()) throw input_error(s.file + ": field 'study." + key + "' holds " + v.dump() + ", not a string");
        const json& seeds = s.doc["study"]["seeds"];
        if (seeds.size() != 2 || !seeds[0].is_number_unsigned() || !seeds[1].is_number_unsigned() || seeds[0] > seeds[1])
          throw input_error(s.file + ": field 'study.seeds' is " + seeds.dump() + ", not [first, last] with first <= last");
        if (s.doc["study"]["scenarios"].empty()) throw input_error(s.file + ": field 'study.scenarios' is empty");
      },
      [](const json& doc) {
        const json& st = doc["study"];
        return st["scenarios"].size() * std::max<std::size_t>(1, st["variants"].size()) *
               static_cast<std::size_t>(st["seeds"][1].get<std::uint64_t>() - st["seeds"][0].get<std::uint64_t>() + 1);
      }};
  return kind;
}

}  // namespace

int compare_command(const compare_options& o, std::ostream& out) {
  if (o.first_seed > o.last_seed) throw input_error("--seeds: the first seed must not exceed the last");
  const compare_plan p = plan_of(o, true);
  std::vector<seed_run> runs = runs_of(p, o);
  if (!o.shard) {
    std::vector<std::size_t> all(runs.size());
    for (std::size_t k = 0; k < runs.size(); ++k) all[k] = k;
    execute(runs, all, o.jobs);
    print_table(out, o, p, studies_of(runs, p.studies.size(), o.last_seed - o.first_seed + 1));
    return 0;
  }
  // A shard: its runs (shard_cells) into its file, the study's identity first.
  if (o.out_dir.empty()) throw input_error("compare --shard: give --out DIR for the shard file");
  const std::vector<std::size_t> mine = shard_cells(runs.size(), *o.shard);
  const std::string name = "compare-shard-" + std::to_string(o.shard->index) + "-of-" + std::to_string(o.shard->count) + ".json";
  prepare_out_dir(o.out_dir, o.force, [&name](const std::string& n) { return n == name; });
  json j = detail::shard_header(compare_kind(), *o.shard);
  json hashes = json::array();
  for (const auto& [path, sets] : p.studies) hashes.push_back(detail::text_hash(load_scenario(*path, o.first_seed, plant_engines(), *sets).text));
  j["study"] = {{"scenarios", o.scenario_paths}, {"hashes", hashes},       {"seeds", {o.first_seed, o.last_seed}},
                {"overrides", o.overrides},      {"variants", o.variants}};
  execute(runs, mine, o.jobs);
  j["runs"] = json::array();
  for (std::size_t k : mine) {
    json rms = json::array();
    for (const auto& v : runs[k].rms) rms.push_back(v ? json(*v) : json(nullptr));
    j["runs"].push_back({{"run", k}, {"seed", runs[k].seed}, {"name", runs[k].name}, {"rms_e_last10", rms}});
  }
  const auto file = std::filesystem::path(o.out_dir) / name;
  detail::write_shard_file(file.string(), j);
  out << "wrote " << file.string() << " (shard " << detail::shard_name(*o.shard) << ": " << mine.size() << " of " << runs.size() << " runs)\n";
  return 0;
}

int compare_merge_command(const std::vector<std::string>& shards, std::ostream& out) {
  const detail::merged_shards m = detail::merge_shards(compare_kind(), shards);
  const json& st = m.docs.front().doc["study"];
  compare_options o;
  o.scenario_paths = st["scenarios"].get<std::vector<std::string>>();
  o.first_seed = st["seeds"][0].get<std::uint64_t>();
  o.last_seed = st["seeds"][1].get<std::uint64_t>();
  o.overrides = st["overrides"].get<std::vector<std::string>>();
  o.variants = st["variants"].get<std::vector<std::string>>();
  const compare_plan p = plan_of(o, false);
  std::vector<seed_run> runs = runs_of(p, o);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const auto& [s, r] = m.items[k];
    const std::string where = s->file + ": not a shard file: run " + std::to_string(k) + ": field '";
    if (!r->contains("name") || !(*r)["name"].is_string()) throw input_error(where + "name' is missing or not a string");
    if (!r->contains("seed") || (*r)["seed"] != runs[k].seed)
      throw input_error(s->file + ": run " + std::to_string(k) + " is not the run of seed " + std::to_string(runs[k].seed) + " there");
    if (!r->contains("rms_e_last10") || !(*r)["rms_e_last10"].is_array()) throw input_error(where + "rms_e_last10' is missing or not an array");
    runs[k].name = (*r)["name"].get<std::string>();
    for (const json& v : (*r)["rms_e_last10"]) {
      if (!v.is_null() && !v.is_number()) throw input_error(where + "rms_e_last10' holds " + v.dump() + ", not a number or null");
      runs[k].rms.push_back(v.is_null() ? std::nullopt : std::optional<double>(v.get<double>()));
    }
  }
  print_table(out, o, p, studies_of(runs, p.studies.size(), o.last_seed - o.first_seed + 1));
  return 0;
}

}  // namespace armada
