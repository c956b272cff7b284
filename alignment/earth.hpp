#pragma once

#include <Eigen/Core>

#include "alignment/units.hpp"

/// WGS-84 constants [SI].
namespace alignment::wgs84 {
inline constexpr double a = 6378137.0;               ///< semi-major axis [m]
inline constexpr double f = 1.0 / 298.257223563;     ///< flattening
inline constexpr double omega_ie = 7.2921151467e-5;  ///< Earth rotation rate [rad/s]
inline constexpr double gm = 3.986004418e14;     ///< geocentric gravitational constant [m^3/s^2]
inline constexpr double gamma_e = 9.7803253359;  ///< normal gravity at the equator [m/s^2]
inline constexpr double k_somigliana = 0.00193185265241;  ///< Somigliana's constant
inline constexpr double e2 = 6.69437999014e-3;            ///< first eccentricity squared
}  // namespace alignment::wgs84

namespace alignment {

/// Where the bench stands: geodetic latitude and height above the ellipsoid.
struct Site {
  double latitude_rad = 0.0;
  double height_m = 0.0;
};

/// WGS-84 normal gravity at a latitude and height (Somigliana, with the second-order
/// free-air correction) [m/s^2].
double normal_gravity(const Site& site);

/// Earth rotation rate in the ENU navigation frame: [0, omega cos L, omega sin L] [rad/s].
Eigen::Vector3d earth_rate_n(const Site& site);

/// Specific force sensed on a static base, ENU frame: [0, 0, +g] [m/s^2].
Eigen::Vector3d static_specific_force_n(const Site& site);

/// What an IMU at rest senses, in body axes.
struct RestInput {
  Eigen::Vector3d specific_force_b;  ///< C_n^b [0, 0, g] [m/s^2]
  Eigen::Vector3d rate_b;            ///< C_n^b omega_ie^n [rad/s]
};
/// What an IMU at rest at attitude `c_bn` (C_b^n) senses on `site`.
RestInput rest_input(const Eigen::Matrix3d& c_bn, const Site& site);

}  // namespace alignment
