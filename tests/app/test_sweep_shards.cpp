// Sharded sweeps and compares: which cells a shard runs, that merged shards are the unsharded
// bytes, and that every merge of shards that are not exactly one study's is refused by name.
#include "armada/commands.hpp"
#include "armada/error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <unistd.h>

namespace fs = std::filesystem;
using armada::sweep_shard;

namespace {

TEST(ShardCells, EveryCellOnceAndBalanced) {
  for (std::size_t cells : {0u, 1u, 4u, 7u, 12u, 25u})
    for (int n = 1; n <= 9; ++n) {
      std::vector<int> owner(cells, -1);
      std::size_t fewest = cells, most = 0;
      for (int i = 0; i < n; ++i) {
        const auto mine = armada::shard_cells(cells, {i, n});
        EXPECT_TRUE(std::is_sorted(mine.begin(), mine.end()));
        fewest = std::min(fewest, mine.size());
        most = std::max(most, mine.size());
        for (std::size_t c : mine) {
          ASSERT_LT(c, cells);
          EXPECT_EQ(owner[c], -1) << "cell " << c << " in two shards of " << n;
          owner[c] = i;
        }
      }
      EXPECT_TRUE(std::all_of(owner.begin(), owner.end(), [](int o) { return o >= 0; })) << cells << " cells, " << n << " shards";
      EXPECT_LE(most - std::min(fewest, most), 1u) << cells << " cells, " << n << " shards";
    }
  EXPECT_EQ(armada::shard_cells(7, {1, 3}), (std::vector<std::size_t>{1, 4}));
  EXPECT_EQ(armada::shard_file_name({2, 4}), "sweep-shard-2-of-4.json");
}

TEST(ShardCells, RefusesBadShards) {
  for (sweep_shard s : {sweep_shard{4, 4}, sweep_shard{-1, 4}, sweep_shard{0, 0}}) EXPECT_THROW(armada::shard_cells(4, s), armada::input_error);
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A 2 x 3 grid of the minimal scenario, 0.2 s per cell: unsharded in `unsharded/`, in three
/// shards in `shards/` (one folder), once per test binary.
class SweepMerge : public ::testing::Test {
 protected:
  static fs::path root;
  static armada::sweep_options grid(const std::string& out) {
    armada::sweep_options o;
    o.scenario_path = std::string(ARMADA_SOURCE_DIR) + "/tests/scenarios/good-minimal.yaml";
    o.delays = {0, 0.02};
    o.losses = {0, 0.1, 0.5};
    o.duration = 0.2;
    o.out_dir = out;
    o.force = true;
    return o;
  }
  static void SetUpTestSuite() {
    root = fs::temp_directory_path() / ("armada_app_tests_" + std::to_string(::getpid()));
    fs::remove_all(root);
    std::ostringstream log;
    ASSERT_EQ(armada::sweep_command(grid((root / "unsharded").string()), log), 0);
    for (int i = 0; i < 3; ++i) {
      auto o = grid((root / "shards").string());
      o.shard = sweep_shard{i, 3};
      ASSERT_EQ(armada::sweep_command(o, log), 0);
    }
  }
  static void TearDownTestSuite() { fs::remove_all(root); }

  /// The three shard files copied to a folder of this test, the i-th changed by `edit`.
  std::vector<std::string> shards_with(const std::string& name, int i, const std::function<void(nlohmann::json&)>& edit) {
    const fs::path dir = root / name;
    fs::create_directories(dir);
    std::vector<std::string> files;
    for (int k = 0; k < 3; ++k) {
      const fs::path from = root / "shards" / armada::shard_file_name({k, 3}), to = dir / from.filename();
      auto doc = nlohmann::json::parse(read(from));
      if (k == i) edit(doc);
      std::ofstream(to) << doc.dump(1);
      files.push_back(to.string());
    }
    return files;
  }
  /// The merge of `shards` fails with a message holding every one of `parts`.
  void expect_refused(const std::vector<std::string>& shards, const std::vector<std::string>& parts) {
    armada::sweep_merge_options m{(root / "refused").string(), shards, true};
    std::ostringstream log;
    try {
      armada::sweep_merge_command(m, log);
      ADD_FAILURE() << "the merge was not refused";
    } catch (const armada::input_error& e) {
      for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << "'" << p << "' not in: " << e.what();
    }
    EXPECT_FALSE(fs::exists(root / "refused" / "sweep.csv"));
  }
};
fs::path SweepMerge::root;

TEST_F(SweepMerge, ShardsMergeToTheUnshardedBytes) {
  std::ostringstream log;
  ASSERT_EQ(armada::sweep_merge_command({(root / "merged").string(), {(root / "shards").string()}, true}, log), 0);
  for (const char* f : {"sweep.csv", "sweep.html"}) EXPECT_EQ(read(root / "merged" / f), read(root / "unsharded" / f)) << f;
  const std::string csv = read(root / "merged" / "sweep.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 6 * 2) << "a header and a row per cell and follower";
}

TEST_F(SweepMerge, ShardFilesNamedOneByOneToo) {
  std::vector<std::string> files;
  for (int k : {2, 0, 1}) files.push_back((root / "shards" / armada::shard_file_name({k, 3})).string());
  std::ostringstream log;
  ASSERT_EQ(armada::sweep_merge_command({(root / "merged-files").string(), files, true}, log), 0);
  EXPECT_EQ(read(root / "merged-files" / "sweep.csv"), read(root / "unsharded" / "sweep.csv"));
}

TEST_F(SweepMerge, RefusesAMissingShard) {
  const auto files = shards_with("missing", -1, [](nlohmann::json&) {});
  expect_refused({files[0], files[2]}, {"missing shards: 1/3", files[0], files[2]});
}

TEST_F(SweepMerge, RefusesAShardGivenTwice) {
  const auto files = shards_with("twice", -1, [](nlohmann::json&) {});
  expect_refused({files[0], files[1], files[2], (root / "shards" / armada::shard_file_name({1, 3})).string()},
                 {"overlapping shards: shard 1/3 is given twice", files[1]});
}

TEST_F(SweepMerge, RefusesDifferentSweeps) {
  const std::vector<std::tuple<std::function<void(nlohmann::json&)>, std::string>> cases = {
      {[](nlohmann::json& j) { j["armada_version"] = "0.0.1"; }, "armada version differs"},
      {[](nlohmann::json& j) { j["scenario"]["hash"] = "0123456789abcdef"; }, "scenario (its text after --set) differs"},
      {[](nlohmann::json& j) { j["grid"]["losses"][1] = 0.2; }, "grid (--loss) differs"},
      {[](nlohmann::json& j) { j["grid"]["delays"].push_back(1); }, "grid (--delay) differs"},
      {[](nlohmann::json& j) { j["grid"]["duration"] = 0.3; }, "grid (--duration) differs"},
      {[](nlohmann::json& j) { j["grid"]["links"] = "plant"; }, "grid (--links) differs"},
      {[](nlohmann::json& j) { j["grid"]["overrides"].push_back("seed=3"); }, "grid (--set) differs"},
      {[](nlohmann::json& j) { j["shard"]["count"] = 4; }, "shard count N differs"},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const auto files = shards_with("different-" + std::to_string(k), 2, std::get<0>(cases[k]));
    expect_refused(files, {"shards of different studies", std::get<1>(cases[k]), files[0], files[2]});
  }
}

TEST_F(SweepMerge, RefusesCellsOfAnotherShard) {
  const auto other = nlohmann::json::parse(read(root / "shards" / armada::shard_file_name({0, 3})))["cells"][0];
  auto files = shards_with("overlap", 1, [&](nlohmann::json& j) { j["cells"].push_back(other); });
  expect_refused(files, {"overlapping shards", files[1], "cell 0, one of shard 0/3"});
  files = shards_with("dup", 1, [&](nlohmann::json& j) { j["cells"].push_back(j["cells"][0]); });
  expect_refused(files, {"overlapping cells", files[1], "cell 1 twice"});
}

TEST_F(SweepMerge, RefusesMissingCells) {
  const auto files = shards_with("missing-cell", 1, [](nlohmann::json& j) { j["cells"].erase(1); });
  expect_refused(files, {"missing cells", files[1], "shard 1/3", "cell(s) 4"});
}

TEST_F(SweepMerge, RefusesMalformedShardFiles) {
  const std::vector<std::tuple<std::function<void(nlohmann::json&)>, std::string>> cases = {
      {[](nlohmann::json& j) { j.erase("grid"); }, "field 'grid.links' is missing"},
      {[](nlohmann::json& j) { j["grid"]["links"] = 3; }, "field 'grid.links' is not a string"},
      {[](nlohmann::json& j) { j["shard"]["index"] = 5; }, "field 'shard' is 5/3"},
      {[](nlohmann::json& j) { j["armada_sweep_shard"] = 2; }, "shard format 1"},
      {[](nlohmann::json& j) { j["cells"][0].erase("rms_e_last10"); }, "cell 1: field 'rms_e_last10' is missing"},
      {[](nlohmann::json& j) { j["cells"][0]["samples_sent"] = -3; }, "cell 1: field 'samples_sent' is not an integer >= 0"},
      {[](nlohmann::json& j) { j["cells"][0]["diverged"].push_back(true); }, "one value per follower (2)"},
      {[](nlohmann::json& j) { j["cells"][0]["delay"] = 0.5; }, "not its place in the grid"},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const auto files = shards_with("malformed-" + std::to_string(k), 1, std::get<0>(cases[k]));
    expect_refused(files, {files[1], std::get<1>(cases[k])});
  }
  const fs::path junk = root / "junk.json";
  std::ofstream(junk) << "{ not json";
  expect_refused({junk.string()}, {junk.string(), "not JSON"});
  expect_refused({(root / "unsharded").string()}, {"holds no shard file"});
}

}  // namespace

namespace {

/// A compare of the minimal scenario over seeds 1-5 (0.2 s runs): the table unsharded, and
/// `armada compare merge` of its 3 shards, some edited.
class CompareMerge : public ::testing::Test {
 protected:
  fs::path dir;
  armada::compare_options study;
  void SetUp() override {
    dir = fs::temp_directory_path() / ("armada_app_tests_compare_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    study.scenario_paths = {std::string(ARMADA_SOURCE_DIR) + "/tests/scenarios/good-minimal.yaml"};
    study.first_seed = 1;
    study.last_seed = 5;
    study.overrides = {"time.duration=0.2"};
    study.variants = {"g10: follower_defaults.controller.gamma=10", "g3: follower_defaults.controller.gamma=3"};
    for (int i = 0; i < 3; ++i) {
      auto o = study;
      o.shard = sweep_shard{i, 3};
      o.out_dir = (dir / ("shard-" + std::to_string(i))).string();
      std::ostringstream log;
      ASSERT_EQ(armada::compare_command(o, log), 0);
    }
  }
  void TearDown() override { fs::remove_all(dir); }
  std::string shard(int i) const { return (dir / ("shard-" + std::to_string(i)) / ("compare-shard-" + std::to_string(i) + "-of-3.json")).string(); }
  void edit(int i, const std::function<void(nlohmann::json&)>& f) const {
    auto doc = nlohmann::json::parse(read(shard(i)));
    f(doc);
    std::ofstream(shard(i)) << doc.dump(1);
  }
  std::string refusal() const {
    std::ostringstream table;
    try {
      armada::compare_merge_command({shard(0), shard(1), shard(2)}, table);
    } catch (const armada::input_error& e) {
      EXPECT_EQ(table.str(), "") << "a refused merge prints no table";
      return e.what();
    }
    ADD_FAILURE() << "the merge was not refused";
    return "";
  }
};

TEST_F(CompareMerge, ShardsPrintTheUnshardedTable) {
  std::ostringstream unsharded, merged;
  ASSERT_EQ(armada::compare_command(study, unsharded), 0);
  ASSERT_EQ(armada::compare_merge_command({shard(2), shard(0), shard(1)}, merged), 0);
  EXPECT_EQ(merged.str(), unsharded.str());
  EXPECT_NE(merged.str().find("| g10 | g3 |"), std::string::npos) << merged.str();
}

TEST_F(CompareMerge, RefusesWhatIsNotOneCompare) {
  edit(1, [](nlohmann::json& j) { j["study"]["variants"][1] = "g4: follower_defaults.controller.gamma=4"; });
  EXPECT_NE(refusal().find("variants (--variant) differs"), std::string::npos);
  SetUp();
  edit(2, [](nlohmann::json& j) { j["runs"].erase(0); });
  EXPECT_NE(refusal().find("missing runs: " + shard(2) + " (shard 2/3) lacks run(s) 2"), std::string::npos);
  SetUp();
  edit(0, [](nlohmann::json& j) { j["runs"][1]["seed"] = 9; });
  EXPECT_NE(refusal().find(shard(0) + ": run 3 is not the run of seed 4"), std::string::npos);
  SetUp();
  edit(0, [](nlohmann::json& j) { j["runs"][0]["rms_e_last10"][0] = "x"; });
  EXPECT_NE(refusal().find("run 0: field 'rms_e_last10' holds \"x\""), std::string::npos);
  SetUp();
  edit(1, [](nlohmann::json& j) { j["study"]["seeds"] = {5, 1}; });
  EXPECT_NE(refusal().find(shard(1) + ": field 'study.seeds' is [5,1]"), std::string::npos);
}

}  // namespace
