// libFuzzer target: the CDR sample decoder (libs/dds cdr_decoder) on arbitrary bytes, for
// every wire type. The first input byte picks the type, the rest is the serialized sample
// (encapsulation header + XCDR1/2 payload, as a recording holds it). Each input is decoded
// twice into the same sample (the decoder reuses sequence storage). Findings: a crash or
// sanitizer report, a decoded sequence whose length exceeds its bound or its buffer (every
// element is read here, in instrumented code), a string without its terminator.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>

#include "armada/dds/cdr.hpp"
#include "armada/dds/types.hpp"

namespace {

double sink = 0;

[[noreturn]] void finding(const char* what) {
  std::fprintf(stderr, "cdr_fuzz: %s\n", what);
  std::abort();
}

template <class Seq>
void walk_seq(const Seq& s, std::uint32_t bound) {
  if (s._length > bound || s._length > s._maximum) finding("sequence length beyond its bound");
  if (s._length > 0 && s._buffer == nullptr) finding("sequence with a length and no buffer");
  for (std::uint32_t i = 0; i < s._length; ++i) sink += static_cast<double>(s._buffer[i]);
}
template <std::size_t N>
void walk_str(const char (&s)[N]) {
  if (std::memchr(s, '\0', N) == nullptr) finding("bounded string without its terminator");
  sink += static_cast<double>(std::strlen(s));
}
void walk_header(const armada_SampleHeader& h) { sink += static_cast<double>(h.step + h.run_id); }

void walk(const armada_LeaderState& s) {
  walk_header(s.header);
  for (const auto* v : {&s.x_d, &s.xd_dot, &s.xd_ddot, &s.v}) walk_seq(*v, armada_MAX_VECTOR);
}
void walk(const armada_EndEffectorState& s) {
  walk_header(s.header);
  walk_seq(s.x, armada_MAX_VECTOR);
  walk_seq(s.x_dot, armada_MAX_VECTOR);
}
void walk(const armada_JointState& s) {
  walk_header(s.header);
  walk_seq(s.q, armada_MAX_VECTOR);
  walk_seq(s.q_dot, armada_MAX_VECTOR);
}
void walk(const armada_TorqueCommand& s) {
  walk_header(s.header);
  walk_seq(s.tau, armada_MAX_VECTOR);
}
void walk(const armada_NeighbourList& s) {
  walk_header(s.header);
  walk_seq(s.neighbour_ids, armada_MAX_NEIGHBOURS);
  walk_seq(s.neighbour_weights, armada_MAX_NEIGHBOURS);
}
void walk(const armada_ControllerDiagnostics& s) {
  walk_header(s.header);
  walk_seq(s.theta_hat, armada_MAX_PARAMS);
  walk_seq(s.e, armada_MAX_VECTOR);
  walk_str(s.law);
  if (s.parameter_names == nullptr) finding("a string member decoded to no string");
  sink += static_cast<double>(std::strlen(s.parameter_names));
}
void walk(const armada_ServiceEvent& s) {
  walk_header(s.header);
  walk_str(s.text);
  walk_str(s.service);
  walk_str(s.peer);
}
void walk(const armada_LoopTiming& s) {
  walk_header(s.header);
  walk_str(s.service);
}
void walk(const armada_LinkStats& s) {
  walk_header(s.header);
  walk_str(s.link);
}
void walk(const armada_LinkFaultLog& s) {
  walk_header(s.header);
  walk_seq(s.sent_step, armada_MAX_FAULT_LOG);
  walk_seq(s.from_id, armada_MAX_FAULT_LOG);
  walk_seq(s.delay_steps, armada_MAX_FAULT_LOG);
}

template <class T>
void decode(std::span<const std::byte> bytes) {
  T sample{};
  armada::dds::cdr_decoder<T> d;
  for (int round = 0; round < 2; ++round)
    if (d.decode(bytes, sample)) walk(sample);
    else if (d.error().empty()) finding("a refusal without a reason");
  dds_sample_free(&sample, armada::dds::topic_traits<T>::descriptor, DDS_FREE_CONTENTS);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data) + 1, size - 1);
  switch (data[0] % 10) {
    case 0: decode<armada_LeaderState>(bytes); break;
    case 1: decode<armada_EndEffectorState>(bytes); break;
    case 2: decode<armada_JointState>(bytes); break;
    case 3: decode<armada_TorqueCommand>(bytes); break;
    case 4: decode<armada_NeighbourList>(bytes); break;
    case 5: decode<armada_ControllerDiagnostics>(bytes); break;
    case 6: decode<armada_ServiceEvent>(bytes); break;
    case 7: decode<armada_LoopTiming>(bytes); break;
    case 8: decode<armada_LinkStats>(bytes); break;
    case 9: decode<armada_LinkFaultLog>(bytes); break;
  }
  return 0;
}
