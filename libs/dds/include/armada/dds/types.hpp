#pragma once
/// The armada wire types (generated from idl/armada.idl into `armada.h`) and their
/// `topic_traits`: the descriptors of the types as declared (@appendable: XCDR2) and of
/// their XCDR1 variant (`armada_xcdr1.h`: @final, the same C structs and type names;
/// idl/CMakeLists.txt), which a participant of `data_representation::xcdr1` uses.
/// Default topic names are the IDL type names.
#include "armada.h"
#include "armada_xcdr1.h"
#include "armada/dds/topic.hpp"

#include <string>
#include <string_view>
#include <vector>

#define ARMADA_DDS_TOPIC_TRAITS(T)                                          \
  template <>                                                               \
  struct topic_traits<armada_##T> {                                         \
    static constexpr const dds_topic_descriptor_t* descriptor = &armada_##T##_desc; \
    static constexpr const dds_topic_descriptor_t* xcdr1_descriptor = &armada_##T##_xcdr1_desc; \
    static constexpr std::string_view name = #T;                            \
  }

namespace armada::dds {

ARMADA_DDS_TOPIC_TRAITS(LeaderState);
ARMADA_DDS_TOPIC_TRAITS(EndEffectorState);
ARMADA_DDS_TOPIC_TRAITS(JointState);
ARMADA_DDS_TOPIC_TRAITS(TorqueCommand);
ARMADA_DDS_TOPIC_TRAITS(NeighbourList);
ARMADA_DDS_TOPIC_TRAITS(ControllerDiagnostics);
ARMADA_DDS_TOPIC_TRAITS(ServiceEvent);
ARMADA_DDS_TOPIC_TRAITS(LoopTiming);
ARMADA_DDS_TOPIC_TRAITS(LinkStats);
ARMADA_DDS_TOPIC_TRAITS(LinkFaultLog);
ARMADA_DDS_TOPIC_TRAITS(ServiceReport);

/// ControllerDiagnostics.parameter_names: a law's parameter names joined by commas (a law's
/// names have none: controller_law's contract, checked for plugins). Empty: no names.
inline std::string join_parameter_names(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out.append(out.empty() ? "" : ",").append(n);
  return out;
}
inline std::vector<std::string> split_parameter_names(const char* joined) {
  std::vector<std::string> out;
  if (!joined || !*joined) return out;
  const std::string_view s(joined);
  for (std::size_t at = 0;;) {
    const std::size_t comma = s.find(',', at);
    out.emplace_back(s.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at));
    if (comma == std::string_view::npos) return out;
    at = comma + 1;
  }
}

}  // namespace armada::dds

#undef ARMADA_DDS_TOPIC_TRAITS
