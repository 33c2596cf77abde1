#pragma once
/// The logger's MCAP recording of a run: every topic, as the bytes that travelled (XCDR2, or
/// XCDR1 with dds.representation: xcdr1) with `omgidl` schemas (armada.idl as declared,
/// which Foxglove decodes either way), plus the scenario and the topology as attachment and
/// metadata, and per-stream counts.
///
/// Times: a message's log_time is the sample's simulated time (header.t_ns), so that a
/// player shows the run on the simulation's clock; its publish_time is the wall time
/// (ns since the Unix epoch) at which the logger took it from DDS.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "armada/dds/dds.hpp"
#include "armada/record/mcap.hpp"
#include "armada/recorder.hpp"
#include "armada/services/context.hpp"

namespace armada::svc {

class run_recording {
public:
  /// Creates the file and writes the run's metadata and the scenario. Throws
  /// std::runtime_error naming the file.
  run_recording(const std::filesystem::path& file, const run_context& ctx, const record::writer_options& options = {});

  /// The channel of DDS topic `topic` (type T). `stepped`: every sender publishes every
  /// step, so missing steps are counted as gaps.
  template <dds::topic_type T>
  std::uint16_t channel(const std::string& topic, bool stepped) {
    return channel_for(topic, dds::topic_traits<T>::name, stepped);
  }
  /// Records one sample taken from DDS.
  void record(std::uint16_t channel, const armada_SampleHeader& h, std::span<const std::byte> cdr);
  /// Closes the open chunk if it is old enough (bounded loss if the logger is killed).
  void flush_if_due() { writer_.flush_if_due(); }
  /// Closes the current chunk and writes it out now (readable up to here).
  void flush_chunk() { writer_.flush(); }
  /// Writes the counts as metadata ("armada.recording") and closes the file. Idempotent.
  void finish();
  /// What was recorded, per topic and sender.
  recording_info info() const;

private:
  std::uint16_t channel_for(const std::string& topic, std::string_view type, bool stepped);
  struct channel_state {
    std::string topic;
    bool stepped = false;
    std::uint32_t sequence = 0;
    std::map<std::uint32_t, recorded_stream> by_sender;
  };
  std::string file_name_;
  record::mcap_writer writer_;
  std::map<std::string, std::uint16_t> schemas_;  // by type name
  std::map<std::uint16_t, channel_state> channels_;
  std::map<std::string, std::string> channel_metadata_;
  bool finished_ = false;
};

}  // namespace armada::svc
