#pragma once
/// armada's C++ layer over Cyclone DDS's C API (umbrella header).
///
/// Call order: `domain` (configuration) -> `participant` -> `topic<T>`,
/// `publisher`/`subscriber` (partition) -> `writer<T>`/`reader<T>` (QoS) ->
/// `status_listener` / `waitset`. Every failing DDS call throws `armada::dds::error`.
#include "armada/dds/cdr.hpp"
#include "armada/dds/config.hpp"
#include "armada/dds/entity.hpp"
#include "armada/dds/error.hpp"
#include "armada/dds/events.hpp"
#include "armada/dds/participant.hpp"
#include "armada/dds/qos.hpp"
#include "armada/dds/reader.hpp"
#include "armada/dds/sequence.hpp"
#include "armada/dds/topic.hpp"
#include "armada/dds/types.hpp"
#include "armada/dds/waitset.hpp"
#include "armada/dds/writer.hpp"
