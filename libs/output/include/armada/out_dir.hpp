#pragma once
/// The output folder of a command (--out, --csv): one rule for every command that writes one
/// (simulate, run, launch, sweep, export). The folder is created if missing; if it holds the
/// outputs of an earlier run, the command refuses (input_error naming them and --force)
/// before it writes anything, or with --force removes exactly those and goes on. Files that
/// are not outputs of the command are never touched.
#include <functional>
#include <string>

namespace armada {

/// `ours(name)`: whether a file or folder called `name` in `dir` is one of the command's
/// outputs; `flag` is how the command line names the folder ("--out", "--csv").
void prepare_out_dir(const std::string& dir, bool force, const std::function<bool(const std::string& name)>& ours,
                     const std::string& flag = "--out");

/// The help text of --force, the same on every command.
inline constexpr const char* force_help = "Replace the outputs of an earlier run in the output folder (else a folder holding them is refused)";

}  // namespace armada
