#pragma once

#include <array>
#include <vector>

namespace ems::learning {

constexpr int kProprioDim = 11;

// The proprio vector the learned policies see: TCP position (3), the first two columns
// of the TCP rotation matrix (6, continuous where axis-angle flips near pi, which is
// where a downward gripper lives), finger openings (2).
std::array<float, kProprioDim> ProprioFeatures(const double position_m[3], const double axis_angle_rad[3],
                                               const double fingers_m[2]);

}  // namespace ems::learning
