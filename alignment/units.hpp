#pragma once

/// Units and constants, the one module of them: the project works in SI inside and converts at
/// the edges with these (angle_deg * deg, degrees(angle_rad), rate_dph * deg / hour,
/// bias_ug * 1e-6 * g0).
namespace alignment {

inline constexpr double pi = 3.14159265358979323846;
inline constexpr double two_pi = 2.0 * pi;  ///< one turn [rad]
inline constexpr double deg = pi / 180.0;   ///< one degree [rad]
inline constexpr double hour = 3600.0;      ///< one hour [s]
inline constexpr double g0 = 9.80665;  ///< standard gravity, the unit "g" of sensor specs [m/s^2]

/// An angle in degrees, for files, messages and reports (`_deg` keys): `rad / deg`.
constexpr double degrees(double rad) {
  return rad / deg;
}

}  // namespace alignment
