#pragma once
/// Move-only ownership of one Cyclone DDS entity handle.
#include <dds/dds.h>

#include <string_view>
#include <utility>

namespace armada::dds {

/// Owns one `dds_entity_t`: the destructor calls `dds_delete`, which also deletes
/// the entity's children. Deleting a parent first is safe: the child's later
/// `dds_delete` fails quietly. Never throws on destruction. An empty entity holds 0.
class entity {
public:
  entity() noexcept = default;
  /// Adopts `handle`. Throws `armada::dds::error` (naming `what`) when `handle` < 0,
  /// i.e. when the `dds_create_*` call that produced it failed.
  entity(dds_entity_t handle, std::string_view what);

  entity(const entity&) = delete;
  entity& operator=(const entity&) = delete;
  entity(entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  entity& operator=(entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  ~entity() { reset(); }

  /// The raw handle, for Cyclone calls not wrapped here; 0 when empty.
  [[nodiscard]] dds_entity_t get() const noexcept { return handle_; }
  [[nodiscard]] explicit operator bool() const noexcept { return handle_ > 0; }

  /// Deletes the entity now (and its children); no-op when empty.
  void reset() noexcept;
  /// Gives up ownership without deleting.
  [[nodiscard]] dds_entity_t release() noexcept { return std::exchange(handle_, 0); }

  /// The entity's instance handle (as in `dds_sample_info_t::publication_handle`
  /// and the matched statuses). Throws `armada::dds::error`.
  [[nodiscard]] dds_instance_handle_t instance_handle() const;

private:
  dds_entity_t handle_ = 0;
};

}  // namespace armada::dds
