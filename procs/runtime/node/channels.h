#pragma once

// The rig's LCM channel names live in lcmtypes/channels.h (ems::channels); processes
// keep their procs::channels spelling through this alias.
#include "lcmtypes/channels.h"

namespace ems::procs {
namespace channels = ems::channels;
}  // namespace ems::procs
