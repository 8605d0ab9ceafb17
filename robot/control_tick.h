#pragma once
// The control tick every part of the rig counts in: the arm executes one action per tick,
// at 20 Hz as LIBERO. Lockstep messages carry utime = tick x kControlPeriodUs, and sim time
// is tick x kControlPeriodS.

#include <cstdint>

namespace ems::robot {

inline constexpr int64_t kControlPeriodUs = 50000;
inline constexpr double kControlPeriodS = kControlPeriodUs * 1e-6;
inline constexpr double kControlPeriodMs = kControlPeriodUs * 1e-3;

}  // namespace ems::robot
