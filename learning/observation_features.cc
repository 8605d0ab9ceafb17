#include "learning/observation_features.h"

#include <Eigen/Geometry>

namespace ems::learning {

std::array<float, kProprioDim> ProprioFeatures(const double position_m[3], const double axis_angle_rad[3],
                                               const double fingers_m[2]) {
  const Eigen::Vector3d rotation_vector(axis_angle_rad[0], axis_angle_rad[1], axis_angle_rad[2]);
  const double angle = rotation_vector.norm();
  const Eigen::Matrix3d rotation = angle > 1e-12 ? Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix()
                                                 : Eigen::Matrix3d::Identity();
  std::array<float, kProprioDim> features;
  for (int i = 0; i < 3; ++i) features[i] = static_cast<float>(position_m[i]);
  for (int i = 0; i < 3; ++i) features[3 + i] = static_cast<float>(rotation(i, 0));
  for (int i = 0; i < 3; ++i) features[6 + i] = static_cast<float>(rotation(i, 1));
  features[9] = static_cast<float>(fingers_m[0]);
  features[10] = static_cast<float>(fingers_m[1]);
  return features;
}

}  // namespace ems::learning
