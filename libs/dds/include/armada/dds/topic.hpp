#pragma once
/// Typed topics over idlc-generated C types.
#include "armada/dds/entity.hpp"
#include "armada/dds/error.hpp"
#include "armada/dds/participant.hpp"
#include "armada/dds/qos.hpp"

#include <dds/dds.h>

#include <concepts>
#include <string>
#include <string_view>

namespace armada::dds {

/// Maps an idlc-generated C type to its topic descriptor and default topic name.
/// Specialise with
///   static constexpr const dds_topic_descriptor_t* descriptor = &module_T_desc;
///   static constexpr std::string_view name = "T";
/// and optionally, for `data_representation::xcdr1`, the descriptor of the same C type
/// declared @final (same type name):
///   static constexpr const dds_topic_descriptor_t* xcdr1_descriptor = &module_T_xcdr1_desc;
/// (done for all armada types in `armada/dds/types.hpp`).
template <class T>
struct topic_traits;

/// A C type with a `topic_traits` specialisation.
template <class T>
concept topic_type = requires {
  { topic_traits<T>::descriptor } -> std::convertible_to<const dds_topic_descriptor_t*>;
  { topic_traits<T>::name } -> std::convertible_to<std::string_view>;
};

/// `topic_traits<T>::xcdr1_descriptor`, or null for a type without one.
template <topic_type T>
[[nodiscard]] constexpr const dds_topic_descriptor_t* xcdr1_descriptor_of() noexcept {
  if constexpr (requires { { topic_traits<T>::xcdr1_descriptor } -> std::convertible_to<const dds_topic_descriptor_t*>; })
    return topic_traits<T>::xcdr1_descriptor;
  else
    return nullptr;
}

/// The descriptor of `T` in representation `r`. Throws `armada::dds::error`
/// (BAD_PARAMETER) for xcdr1 and a type without an XCDR1 descriptor.
template <topic_type T>
[[nodiscard]] const dds_topic_descriptor_t* descriptor_of(data_representation r) {
  if (r == data_representation::xcdr2) return topic_traits<T>::descriptor;
  const dds_topic_descriptor_t* d = xcdr1_descriptor_of<T>();
  if (d == nullptr)
    throw_error(DDS_RETCODE_BAD_PARAMETER,
                std::string("topic: type ") + topic_traits<T>::descriptor->m_typename + " has no XCDR1 descriptor");
  return d;
}

/// A topic of type `T`, in the data representation of its participant
/// (`participant::representation`). Give QoS to readers and writers rather than to topics.
template <topic_type T>
class topic : public entity {
public:
  using value_type = T;

  /// Creates (or re-opens) the topic `name` in `pp`. Throws `armada::dds::error`
  /// (INCONSISTENT_POLICY when `pp` has the topic already with another descriptor).
  explicit topic(const participant& pp, std::string_view name = topic_traits<T>::name)
      : entity(dds_create_topic(pp.get(), descriptor_of<T>(pp.representation()), std::string(name).c_str(),
                                nullptr, nullptr),
               "dds_create_topic") {}
  topic(const participant& pp, std::string_view name, const qos& q)
      : entity(dds_create_topic(pp.get(), descriptor_of<T>(pp.representation()), std::string(name).c_str(),
                                q.get(), nullptr),
               "dds_create_topic") {}
};

}  // namespace armada::dds
