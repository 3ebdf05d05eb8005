#pragma once
// SI everywhere (m, s, kg, rad). These constants convert the paper's units at the edges:
// `double d = 2.0 * units::kMillimeter;`, `double shown_cm = z / units::kCentimeter;`.
#include <numbers>

namespace tumbler::units {

inline constexpr double kMeter = 1.0;
inline constexpr double kCentimeter = 1e-2;
inline constexpr double kMillimeter = 1e-3;
inline constexpr double kSecond = 1.0;
inline constexpr double kRadian = 1.0;
inline constexpr double kDegree = std::numbers::pi / 180.0;
inline constexpr double kGramPerCubicCentimeter = 1e3;  // kg/m^3

// Rotation speed: revolutions per minute <-> rad/s, and the period T in s.
inline constexpr double RpmToRadPerSecond(double rpm) { return rpm * 2.0 * std::numbers::pi / 60.0; }
inline constexpr double RadPerSecondToRpm(double omega) { return omega * 60.0 / (2.0 * std::numbers::pi); }
inline constexpr double RpmToPeriod(double rpm) { return 60.0 / rpm; }

}  // namespace tumbler::units
