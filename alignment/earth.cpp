#include "alignment/earth.hpp"

#include <cmath>

namespace alignment {

double normal_gravity(const Site& site) {
  using namespace wgs84;
  const double s2 = std::pow(std::sin(site.latitude_rad), 2);
  const double gamma = gamma_e * (1.0 + k_somigliana * s2) / std::sqrt(1.0 - e2 * s2);
  // m = omega^2 a^2 b / GM, the free-air correction of the WGS-84 definition (NIMA TR8350.2, 4-3).
  const double b = a * (1.0 - f);
  const double m = omega_ie * omega_ie * a * a * b / gm;
  const double h = site.height_m;
  return gamma * (1.0 - 2.0 / a * (1.0 + f + m - 2.0 * f * s2) * h + 3.0 / (a * a) * h * h);
}

Eigen::Vector3d earth_rate_n(const Site& site) {
  return {0.0, wgs84::omega_ie * std::cos(site.latitude_rad),
          wgs84::omega_ie * std::sin(site.latitude_rad)};
}

Eigen::Vector3d static_specific_force_n(const Site& site) {
  return {0.0, 0.0, normal_gravity(site)};
}

RestInput rest_input(const Eigen::Matrix3d& c_bn, const Site& site) {
  return {c_bn.transpose() * static_specific_force_n(site), c_bn.transpose() * earth_rate_n(site)};
}

}  // namespace alignment
