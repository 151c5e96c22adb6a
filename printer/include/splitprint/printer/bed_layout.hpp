#pragma once
// Laying parts out on bed plates: each part's footprint (its outline seen from above in its print
// pose) is rotated about z and packed, as its convex hull's bounding rectangle plus a gap, onto as
// few plates as possible (first fit decreasing over MaxRects free lists). Independent of meshes:
// the caller projects its parts.

#include <splitprint/printer/errors.hpp>
#include <splitprint/printer/toolpath.hpp>

#include <string>
#include <system_error>
#include <vector>

namespace splitprint::printer {

enum class LayoutErrc {
  part_too_large = 1,  // a part fits the bed in no rotation
  bad_footprint,       // fewer than three distinct points, or not finite
  bad_bed,             // bed smaller than its margins
};

const std::error_category& layout_category() noexcept;
std::error_code make_error_code(LayoutErrc e) noexcept;

struct Footprint {
  std::string name;             // used in errors
  std::vector<Point2> outline;  // any points; their convex hull is what is packed
};

struct LayoutOptions {
  double bed_x = 0.0;
  double bed_y = 0.0;
  double gap = 5.0;          // mm kept between parts' hulls
  double edge_margin = 2.0;  // mm kept clear at the bed's edges
};

// Where a part goes: rotate its footprint (and its mesh) about the z axis through the origin by
// rotation_deg, then translate by (dx, dy).
struct Placement {
  int plate = 0;
  double rotation_deg = 0.0;
  double dx = 0.0;
  double dy = 0.0;
  std::vector<Point2> placed_hull;  // the hull where it lands, bed coordinates
};

struct Plate {
  std::vector<int> parts;   // indices into the footprints, in placement order
  double fill_ratio = 0.0;  // hull area of its parts ÷ bed area
};

struct BedLayout {
  std::vector<Placement> placements;  // one per footprint, same order
  std::vector<Plate> plates;
};

// Convex hull, counter-clockwise, without collinear points.
std::vector<Point2> convex_hull(std::vector<Point2> points);
double polygon_area(const std::vector<Point2>& polygon);

Result<BedLayout> layout_parts(const std::vector<Footprint>& parts, const LayoutOptions& options);

}  // namespace splitprint::printer

template <>
struct std::is_error_code_enum<splitprint::printer::LayoutErrc> : std::true_type {};
