#pragma once
// Private to the partitioner: turning a part about its build axis so that its footprint fits the
// bed, where the turn the print pose starts from does not.

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/partition.hpp>

#include <Eigen/Core>

#include <optional>

namespace splitprint::core::partition {

// The turn about +z, in radians, that brings the footprint of the mesh turned by `up` (build
// direction +z) within the bed's x and y with the most room to spare; none when no turn tried
// does. Turns are tried at each edge of the footprint's convex hull laid along x or y, where the
// tightest boxes are, and every half degree: a long part may fit only across the bed's diagonal,
// at a turn no edge gives.
std::optional<double> turn_to_fit(const Mesh& mesh, const Eigen::Matrix3d& up, const BuildVolume& bed);

}  // namespace splitprint::core::partition
