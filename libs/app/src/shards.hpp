#pragma once
// The shard files of a sharded study (`armada sweep --shard`, `armada compare --shard`) and
// the checks every merge makes: each file well-formed, all of one study, every shard once,
// each holding exactly its items (shard_cells).
#include <cstddef>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "armada/commands.hpp"

#include <nlohmann/json.hpp>

namespace armada::detail {

/// One shard file as read: its path (for messages), its document and its I/N.
struct shard_doc {
  std::string file;
  nlohmann::json doc;
  sweep_shard shard;
};

/// `s.doc` at the dotted `path` (e.g. "grid.delays"), which must hold a value of the kind
/// `is` accepts; else input_error naming the file and the field.
const nlohmann::json& field(const shard_doc& s, const std::string& path, bool (nlohmann::json::*is)() const noexcept, const char* kind);

/// What differs between the kinds of study.
struct shard_kind {
  std::string prefix;      ///< file names: PREFIX I-of-N.json, e.g. "sweep-shard-"
  std::string format_key;  ///< the top-level key holding the format number (1)
  std::string writer;      ///< the command that writes them, for messages
  std::string items;       ///< the array of results, e.g. "cells"
  std::string item;        ///< one result's name and index field, e.g. "cell"
  /// Fields every shard of one study shares: dotted path, and how a message names it.
  std::vector<std::pair<std::string, std::string>> same;
  std::function<void(const shard_doc&)> check;         ///< the kind's own fields (throws input_error)
  std::function<std::size_t(const nlohmann::json&)> total;  ///< the study's item count
};

/// The shards named by `args` (files, or folders whose PREFIX*.json are read), checked:
/// returns them and, for every item 0..total-1, its shard and its JSON (in index order).
struct merged_shards {
  std::vector<shard_doc> docs;
  std::vector<std::pair<const shard_doc*, const nlohmann::json*>> items;
};
merged_shards merge_shards(const shard_kind& kind, const std::vector<std::string>& args);

/// "I/N".
std::string shard_name(const sweep_shard& s);

/// Writes `doc` to `file` whole or not at all (a temporary file renamed): a task killed
/// while writing leaves no shard file, so that the merge says the shard is missing.
void write_shard_file(const std::string& file, const nlohmann::json& doc);

/// The shard file's common part: format, version, shard; the caller adds the rest.
nlohmann::json shard_header(const shard_kind& kind, const sweep_shard& shard);

}  // namespace armada::detail
