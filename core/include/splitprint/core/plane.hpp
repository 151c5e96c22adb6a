#pragma once
// An oriented plane {x : normal·x = offset}; normal has unit length. "Above" is the side the normal
// points to.

#include <splitprint/core/mesh.hpp>

namespace splitprint::core {

struct Plane {
  Vec3 normal{0.0, 0.0, 1.0};
  double offset = 0.0;

  // Normalises the normal; throws std::invalid_argument for a zero or non-finite normal.
  static Plane from_normal_offset(const Vec3& normal, double offset);
  static Plane through_point(const Vec3& normal, const Vec3& point);

  double signed_distance(const Vec3& x) const { return normal.dot(x) - offset; }
  Plane flipped() const { return Plane{-normal, -offset}; }
};

}  // namespace splitprint::core
