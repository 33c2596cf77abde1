#pragma once
/// Typed topics over idlc-generated C types.
#include "armada/dds/entity.hpp"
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
/// (done for all armada types in `armada/dds/types.hpp`).
template <class T>
struct topic_traits;

/// A C type with a `topic_traits` specialisation.
template <class T>
concept topic_type = requires {
  { topic_traits<T>::descriptor } -> std::convertible_to<const dds_topic_descriptor_t*>;
  { topic_traits<T>::name } -> std::convertible_to<std::string_view>;
};

/// A topic of type `T`. Give QoS to readers and writers rather than to topics.
template <topic_type T>
class topic : public entity {
public:
  using value_type = T;

  /// Creates (or re-opens) the topic `name` in `pp`. Throws `armada::dds::error`.
  explicit topic(const participant& pp, std::string_view name = topic_traits<T>::name)
      : entity(dds_create_topic(pp.get(), topic_traits<T>::descriptor, std::string(name).c_str(),
                                nullptr, nullptr),
               "dds_create_topic") {}
  topic(const participant& pp, std::string_view name, const qos& q)
      : entity(dds_create_topic(pp.get(), topic_traits<T>::descriptor, std::string(name).c_str(),
                                q.get(), nullptr),
               "dds_create_topic") {}
};

}  // namespace armada::dds
