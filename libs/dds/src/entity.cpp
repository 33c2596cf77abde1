#include "armada/dds/entity.hpp"

#include "armada/dds/error.hpp"

namespace armada::dds {

entity::entity(dds_entity_t handle, std::string_view what) : handle_(check(handle, what)) {}

void entity::reset() noexcept {
  // The result is ignored on purpose: it is < 0 only when the entity is already
  // gone (deleted with its parent), which is the expected case for children.
  if (handle_ > 0)
    static_cast<void>(dds_delete(handle_));
  handle_ = 0;
}

dds_instance_handle_t entity::instance_handle() const {
  dds_instance_handle_t ih = 0;
  check(dds_get_instance_handle(handle_, &ih), "dds_get_instance_handle");
  return ih;
}

}  // namespace armada::dds
