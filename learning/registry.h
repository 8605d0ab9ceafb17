#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace ems::learning {

// The entry of a registry (policy kinds, switcher kinds: anything with `name`) named
// `name`; throws std::invalid_argument naming it and listing the known ones.
template <typename Kind>
const Kind& FindKind(const std::vector<Kind>& kinds, const std::string& name, const std::string& what) {
  std::string known;
  for (const Kind& kind : kinds) {
    if (kind.name == name) return kind;
    known += (known.empty() ? "" : ", ") + kind.name;
  }
  throw std::invalid_argument("unknown " + what + " kind '" + name + "'; known kinds: " + known);
}

}  // namespace ems::learning
