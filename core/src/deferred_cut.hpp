#pragma once
// Private to core: a plane cut that leaves one side's meshes unbuilt until they are asked for. The
// partitioner's union trials read the far side of the part's rest only when the trial's plane
// joins the union, and most trials end before that; building that side's meshes was a good part
// of every trial.

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/plane_cut.hpp>

#include <array>
#include <vector>

namespace splitprint::core::detail {

// What closed_components builds one side of a cut from, kept.
class UnbuiltSide {
 public:
  // The meshes plane_cut gives that side, bit for bit; throws InvalidMesh where plane_cut would
  // have for that side.
  std::vector<Mesh> build() const;

 private:
  friend CutResult plane_cut_building_one_side(const Mesh&, const Plane&, double, const ParallelFor&, int,
                                               UnbuiltSide&);
  std::vector<Vec3> points_;
  std::vector<std::array<int, 3>> triangles_;
  std::vector<int> known_opposite_;
  std::vector<signed char> one_fan_;
};

// plane_cut(mesh, plane, on_plane_tolerance, parallel) with only the side `built_side` (+1 above,
// -1 below) built; the other side's meshes are left empty in the result and its makings in
// `unbuilt`. Throws what plane_cut throws, except where only the other side is at fault: that
// error comes from unbuilt.build().
CutResult plane_cut_building_one_side(const Mesh& mesh, const Plane& plane, double on_plane_tolerance,
                                      const ParallelFor& parallel, int built_side, UnbuiltSide& unbuilt);

}  // namespace splitprint::core::detail
