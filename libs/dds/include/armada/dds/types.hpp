#pragma once
/// The armada wire types (generated from idl/armada.idl into `armada.h`) and their
/// `topic_traits`. Default topic names are the IDL type names.
#include "armada.h"
#include "armada/dds/topic.hpp"

#include <string_view>

#define ARMADA_DDS_TOPIC_TRAITS(T)                                          \
  template <>                                                               \
  struct topic_traits<armada_##T> {                                         \
    static constexpr const dds_topic_descriptor_t* descriptor = &armada_##T##_desc; \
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

}  // namespace armada::dds

#undef ARMADA_DDS_TOPIC_TRAITS
