#pragma once
// The control tick every part of the rig counts in: the arm executes one action per tick,
// at 20 Hz as LIBERO. Lockstep messages carry utime = tick x kControlPeriodUs, and sim time
// is tick x kControlPeriodS.

#include <cstdint>

namespace ems::robot {

// Written out, not derived: 50000 * 1e-6 is 0.049999999999999996, and the physics steps
// and sim times of every episode follow the exact value 0.05.
inline constexpr int64_t kControlPeriodUs = 50000;
inline constexpr double kControlPeriodS = 0.05;
inline constexpr double kControlPeriodMs = 50.0;
static_assert(kControlPeriodUs == 50000 && kControlPeriodS * 1e6 == 50000.0 && kControlPeriodMs * 1e3 == 50000.0,
              "the three control periods must agree");

}  // namespace ems::robot
