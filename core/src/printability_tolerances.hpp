#pragma once
// Numerical tolerances of the printability check, shared with the overhang screen, which must judge
// no face more harshly than the check does.

namespace splitprint::core::printability {

// Heights closer than this fraction of the bounding-box diagonal count as equal (the independent
// checker uses the same 1e-5).
constexpr double kHeightTolerance = 1e-5;
// A face whose doubled area is below this fraction of the squared diagonal is degenerate: its
// normal means nothing, so it is not judged by the CPA condition.
constexpr double kDegenerateArea2 = 1e-12;
// A face exactly at θcrit passes despite rounding in its normal.
constexpr double kCosineSlack = 1e-9;

}  // namespace splitprint::core::printability
