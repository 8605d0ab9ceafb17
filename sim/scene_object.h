#pragma once

#include <array>
#include <string>
#include <vector>

namespace ems::sim {

// The primitive-built object shapes of the task scenes.
enum class ObjectShape { kCube, kBottle, kBowl, kPlate, kBasket };

// Geometry that follows from an object's shape: how tall it is when resting, where a
// gripper holds it, and the region on/in it where another object counts as placed.
struct ShapeGeometry {
  double rest_height_m;       // body origin above the table when resting upright
  double grasp_height_m;      // TCP height above the table for a centred grasp
  double top_height_m;        // highest point above the table
  double footprint_radius_m;  // for non-overlapping layouts
  // As a destination: the region where a placed object counts as on/in it.
  double place_radius_m;    // |xy offset| of the placed object's origin below this
  double support_height_m;  // surface a placed object rests on, above this origin
};

// One object of a scene: a free body named `name`.
struct ObjectSpec {
  std::string name;
  ObjectShape shape = ObjectShape::kCube;
  std::array<float, 4> rgba = {0.8f, 0.2f, 0.2f, 1.0f};
  double mass_kg = 0.05;
};

ShapeGeometry GeometryOf(ObjectShape shape);
const char* ShapeName(ObjectShape shape);

// The MJCF <body> of the object, origin at the world origin (qpos places it).
std::string ObjectMjcf(const ObjectSpec& object);

}  // namespace ems::sim
