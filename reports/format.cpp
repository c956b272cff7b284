#include "reports/format.hpp"

namespace reports {

// "x", "y" or "z" for a body axis index.
std::string axis_name(std::size_t axis) {
  constexpr const char* names[3] = {"x", "y", "z"};
  return axis < 3 ? names[axis] : "axis " + std::to_string(axis);
}

}  // namespace reports
