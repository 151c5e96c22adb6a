#pragma once
// Numerical tolerances of the printability check, shared with the overhang screen, which must judge
// no face more harshly than the check does.

namespace splitprint::core::printability {

// Heights closer than this fraction of the bounding-box diagonal, plus kHeightToleranceMm, count as
// equal: the independent checker's 1e-5 · diagonal + 1e-5 mm. Without the absolute term a vertex
// 1.94 µm above its lowest neighbour on a 193 mm model passed as supported here and failed there.
constexpr double kHeightTolerance = 1e-5;
constexpr double kHeightToleranceMm = 1e-5;
constexpr double height_tolerance(double diagonal) { return kHeightTolerance * diagonal + kHeightToleranceMm; }
// A face whose doubled area is below this fraction of the squared diagonal is degenerate: its
// normal means nothing, so it is not judged by the CPA condition.
constexpr double kDegenerateArea2 = 1e-12;
// A face exactly at θcrit passes despite rounding in its normal.
constexpr double kCosineSlack = 1e-9;

}  // namespace splitprint::core::printability
