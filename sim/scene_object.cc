#include "sim/scene_object.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ems::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kCubeHalfM = 0.02;
constexpr double kBottleRadiusM = 0.022;
constexpr double kBottleHalfHeightM = 0.055;
constexpr double kBowlRadiusM = 0.065;
constexpr double kBowlWallHeightM = 0.045;
constexpr double kPlateRadiusM = 0.085;
constexpr double kPlateHalfThicknessM = 0.006;
constexpr double kBasketHalfM = 0.085;
constexpr double kBasketWallHeightM = 0.06;
constexpr double kWallHalfThicknessM = 0.005;

std::string Rgba(const std::array<float, 4>& c) {
  std::ostringstream out;
  out << c[0] << ' ' << c[1] << ' ' << c[2] << ' ' << c[3];
  return out.str();
}

}  // namespace

ShapeGeometry GeometryOf(ObjectShape shape) {
  switch (shape) {
    case ObjectShape::kCube:
      return {kCubeHalfM, kCubeHalfM, 2 * kCubeHalfM, 0.035, 0.02, kCubeHalfM};
    case ObjectShape::kBottle:
      return {kBottleHalfHeightM, 2 * kBottleHalfHeightM - 0.02, 2 * kBottleHalfHeightM + 0.02, 0.035, 0.0, 0.0};
    case ObjectShape::kBowl:
      return {0.005, 0.03, kBowlWallHeightM + 0.005, 0.08, 0.045, 0.005};
    case ObjectShape::kPlate:
      return {kPlateHalfThicknessM, kPlateHalfThicknessM, 2 * kPlateHalfThicknessM, 0.09, 0.065, kPlateHalfThicknessM};
    case ObjectShape::kBasket:
      return {0.005, 0.03, kBasketWallHeightM + 0.005, 0.11, 0.065, 0.005};
  }
  throw std::invalid_argument("unknown object shape");
}

const char* ShapeName(ObjectShape shape) {
  switch (shape) {
    case ObjectShape::kCube:
      return "cube";
    case ObjectShape::kBottle:
      return "bottle";
    case ObjectShape::kBowl:
      return "bowl";
    case ObjectShape::kPlate:
      return "plate";
    case ObjectShape::kBasket:
      return "basket";
  }
  return "unknown";
}

std::string ObjectMjcf(const ObjectSpec& object) {
  std::ostringstream out;
  const std::string rgba = Rgba(object.rgba);
  const std::string& name = object.name;
  out << "<body name=\"" << name << "\">\n  <freejoint name=\"" << name << "_joint\"/>\n";
  // Geoms get their share of the mass from volume; the first geom names the object.
  switch (object.shape) {
    case ObjectShape::kCube:
      out << "  <geom name=\"" << name << "\" type=\"box\" size=\"" << kCubeHalfM << ' ' << kCubeHalfM << ' '
          << kCubeHalfM << "\" rgba=\"" << rgba << "\" mass=\"" << object.mass_kg
          << "\" friction=\"1.5 0.05 0.001\" condim=\"4\"/>\n";
      break;
    case ObjectShape::kBottle:
      out << "  <geom name=\"" << name << "\" type=\"cylinder\" size=\"" << kBottleRadiusM << ' ' << kBottleHalfHeightM
          << "\" rgba=\"" << rgba << "\" mass=\"" << object.mass_kg << "\" friction=\"1.5 0.05 0.001\" condim=\"4\"/>\n"
          << "  <geom type=\"cylinder\" size=\"0.012 0.01\" pos=\"0 0 " << kBottleHalfHeightM + 0.01 << "\" rgba=\""
          << rgba << "\" mass=\"0.005\"/>\n";
      break;
    case ObjectShape::kPlate:
      out << "  <geom name=\"" << name << "\" type=\"cylinder\" size=\"" << kPlateRadiusM << ' ' << kPlateHalfThicknessM
          << "\" rgba=\"" << rgba << "\" mass=\"" << object.mass_kg << "\"/>\n";
      break;
    case ObjectShape::kBowl:
    case ObjectShape::kBasket: {
      const bool bowl = object.shape == ObjectShape::kBowl;
      const double wall_height = bowl ? kBowlWallHeightM : kBasketWallHeightM;
      const int walls = bowl ? 10 : 4;
      const double radius = bowl ? kBowlRadiusM : kBasketHalfM;
      const double per_geom_mass = object.mass_kg / (walls + 1);
      if (bowl) {
        out << "  <geom name=\"" << name << "\" type=\"cylinder\" size=\"" << radius << " 0.005\" rgba=\"" << rgba
            << "\" mass=\"" << per_geom_mass << "\"/>\n";
      } else {
        out << "  <geom name=\"" << name << "\" type=\"box\" size=\"" << radius << ' ' << radius << " 0.005\" rgba=\""
            << rgba << "\" mass=\"" << per_geom_mass << "\"/>\n";
      }
      // A ring of wall segments (boxes), each tangent to the rim.
      const double half_length = bowl ? radius * std::tan(kPi / walls) + 0.002 : radius;
      for (int i = 0; i < walls; ++i) {
        const double angle = 2 * kPi * i / walls;
        const double cx = radius * std::cos(angle), cy = radius * std::sin(angle);
        out << "  <geom type=\"box\" size=\"" << kWallHalfThicknessM << ' ' << half_length << ' ' << wall_height / 2
            << "\" pos=\"" << cx << ' ' << cy << ' ' << 0.005 + wall_height / 2 << "\" euler=\"0 0 " << angle
            << "\" rgba=\"" << rgba << "\" mass=\"" << per_geom_mass << "\"/>\n";
      }
      break;
    }
  }
  out << "</body>\n";
  return out.str();
}

}  // namespace ems::sim
