#include <splitprint/core/plane.hpp>

#include <cmath>
#include <stdexcept>

namespace splitprint::core {

Plane Plane::from_normal_offset(const Vec3& normal, double offset) {
  const double len = normal.norm();
  if (!std::isfinite(len) || len <= 0.0 || !std::isfinite(offset)) {
    throw std::invalid_argument("a plane needs a finite non-zero normal and a finite offset");
  }
  return Plane{normal / len, offset / len};
}

Plane Plane::through_point(const Vec3& normal, const Vec3& point) {
  Plane p = from_normal_offset(normal, 0.0);
  p.offset = p.normal.dot(point);
  return p;
}

}  // namespace splitprint::core
