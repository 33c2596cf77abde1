#include "armada/out_dir.hpp"

#include <algorithm>
#include <filesystem>
#include <vector>

#include "armada/error.hpp"

namespace armada {

namespace fs = std::filesystem;

void prepare_out_dir(const std::string& dir, bool force, const std::function<bool(const std::string& name)>& ours,
                     const std::string& flag) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw input_error(flag + " " + dir + ": cannot create the folder: " + ec.message());
  std::vector<fs::path> earlier;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (ours(e.path().filename().string())) earlier.push_back(e.path());
  if (ec) throw input_error(flag + " " + dir + ": cannot list the folder: " + ec.message());
  if (earlier.empty()) return;
  std::sort(earlier.begin(), earlier.end());
  if (!force) {
    std::string names;
    for (const auto& p : earlier) names += (names.empty() ? "" : ", ") + p.filename().string();
    throw input_error(flag + " " + dir + " holds the outputs of an earlier run (" + names +
                      "): choose another folder, or pass --force to replace them");
  }
  for (const auto& p : earlier) {
    fs::remove_all(p, ec);
    if (ec) throw input_error("--force: cannot remove " + p.string() + ": " + ec.message());
  }
}

}  // namespace armada
