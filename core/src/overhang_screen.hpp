#pragma once
// A cheap necessary condition for printability, for trying many build directions: the CPA part of
// check_printable restricted to faces that are certainly judged, with no topology. Direction
// searches run the full check only where the screen finds no certain violation; that removes most
// full checks, which dominate the partition search's cost.

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/orientation.hpp>
#include <splitprint/core/printability.hpp>

#include <array>
#include <cstddef>
#include <vector>

namespace splitprint::core {

class OverhangScreen {
 public:
  OverhangScreen(const Mesh& mesh, double theta_crit_deg, const PrintabilityTolerance& tolerance);

  // A lower bound of check_printable's weighted violation area for build direction d (unit) with
  // the bed at the mesh's lowest point; counting stops once the bound alone rules d out.
  double violation_lower_bound(const Vec3& d);
  // The same bound, counted in full (for ranking directions none of which is printable).
  double full_violation_lower_bound(const Vec3& d);
  // Whether a weighted violation of at least `bound` already makes the check fail.
  bool rules_out(double bound) const;
  // The lowest vertex's height along d: min over the vertices of d·p, found chunk by chunk.
  double lowest_height(const Vec3& d);

 private:
  struct Face {
    Vec3 unit_normal;
    double area = 0.0;
    std::array<int, 3> corner{};
  };
  struct Chunk {
    Vec3 centre;
    Vec3 half_extent;
  };
  static constexpr std::size_t kChunkPoints = 32;
  static constexpr std::size_t kGroupChunks = 16;
  double lower_bound(const Vec3& d, bool stop_early);
  // Reorders points_ so that chunks of consecutive points are small boxes; compact maps the mesh's
  // vertices to their new places.
  void sort_points_spatially(std::vector<int>& compact, const Vec3& lo, const Vec3& hi);

  std::vector<Vec3> points_;
  std::vector<Face> faces_;
  std::vector<Chunk> chunks_;  // points_[k * kChunkPoints, (k + 1) * kChunkPoints) lie in chunks_[k]
  std::vector<Chunk> groups_;  // and chunks_[g * kGroupChunks, (g + 1) * kGroupChunks) in groups_[g]
  double chunk_margin_ = 0.0;
  std::vector<double> group_floors_;  // per group, for the direction screened
  double cos_limit_ = 0.0;
  double judged_above_ = 0.0;  // a face with a corner this far above the bed is judged
  double allowed_ = 0.0;       // check_printable's allowed weighted area; 0 means strict
  // The faces that ruled out each of the last kWitnesses directions ruled out by a full count (the
  // oldest replaced first), and the faces counted so far for this one. The count goes on past the
  // point of ruling a direction out, to kWitnessMargin times the allowed area and kWitnessFaces
  // faces, so that the witness still rules out its neighbours.
  struct Witness {
    Vec3 direction;
    std::vector<std::size_t> faces;
  };
  static constexpr std::size_t kWitnesses = 34;
  static constexpr std::size_t kWitnessFaces = 4;
  static constexpr double kWitnessMargin = 3.0;
  void remember_witness(const Vec3& d);
  std::vector<Witness> witnesses_;
  std::size_t next_witness_ = 0;
  std::vector<std::size_t> counted_;
  std::vector<double> highest_corners_;  // per face of the witness tried, or -inf if not beyond θcrit
};

// find_build_direction (orientation.hpp) with a screen already made for `mesh` and its θcrit and
// tolerance, which the caller may have tried other directions on: the same result.
OrientationResult find_build_direction(const Mesh& mesh, double theta_crit_deg, const OrientationOptions& options,
                                       OverhangScreen& screen);

}  // namespace splitprint::core
