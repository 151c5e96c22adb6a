#pragma once
// The paper's printability conditions (§3): CPA (critical protrusion angle) and SF (supporting
// face: no unsupported local minimum), for a build direction and the bed plane.

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/plane.hpp>

#include <vector>

namespace splitprint::core {

// Strict (the default): numerical tolerances only. paper_tolerance() reproduces the authors'
// implementation: faces within 1% of the model's longest side L above the bed are exempt, and a part
// passes while 1 × (area beyond θcrit) + 100 × (area of faces at unsupported minima) < 0.001·L².
// The strict check also judges ridges (below), which the paper's conditions do not see.
struct PrintabilityTolerance {
  double bed_exempt_height = 0.0;      // faces entirely this close to the bed are not checked
  double allowed_weighted_area = 0.0;  // printable while weighted violation area stays below this
  // When positive, the numerical tolerances are relative to this length (the whole model's bounding
  // box diagonal) instead of the part's own, so every part of one model is judged alike, as the
  // independent checker does.
  double length_scale = 0.0;
  bool check_ridges = true;
  // A ridge leaning λ from vertical passes while tan λ ≤ tan(θcrit − 90°) + ridge_slack. Each layer,
  // the corner the ridge makes in the section reaches h·tan λ beyond the layer below, where a face
  // reaches at most h·tan(θcrit − 90°). The perimeter runs out to that corner and back, both ways
  // over the excess, so the toolpath check (printer/toolpath.hpp, a quarter bead of tolerance) and
  // prepare's rule (joined runs up to 3 bead widths w bridged) pass it while the excess is at most
  // w/4 + 1.5 w per layer height h: 1.75 w / h = 3.94 at 0.45 mm beads and 0.2 mm layers, λ up to
  // 80° at θcrit 150°, 78.6° at 135°. What fails is a ridge lying almost flat, a strand in the air.
  double ridge_slack = 3.94;
  // A neighbour holds a vertex up (and an edge counts as sloping) only when lower by this much more
  // than the height tolerance. The partitioner judges with a margin that rounding its parts to
  // float32 cannot undo; 0 judges exactly as the independent checker does.
  double support_margin = 0.0;
  // The faces around a vertex (or edge) with no lower neighbour hold material above it when their
  // area-weighted normal points down by more than this fraction of their area: Σ n·d < −down_slack ·
  // Σ |n|, so that rounding does not make a vertex on a vertical wall hang. The independent checker
  // takes any Σ n·d < 0; the partitioner judges its written parts so (0), and searches with a
  // margin (negative: the normal must point up by that much).
  double down_slack = 1e-12;
  static PrintabilityTolerance strict() { return {}; }
  static PrintabilityTolerance paper(double longest_side) {
    return {0.01 * longest_side, 0.001 * longest_side * longest_side, 0.0, false};
  }
};

struct PrintabilityReport {
  bool printable = false;
  // CPA: faces not on the bed whose normal points down more than theta_crit allows.
  std::vector<Mesh::FaceHandle> overhang_faces;
  double overhang_area = 0.0;
  double worst_angle_deg = 0.0;  // largest inner angle with the bed among faces off the bed
  // SF: vertices and edges off the bed that are local height minima with material above (the
  // area-weighted normal of the faces around them points down). Vertices below the bed plane are
  // unsupported too. Weighted area counts each judged face once, at the worse of its two scores.
  std::vector<Mesh::VertexHandle> unsupported_vertices;
  std::vector<Mesh::EdgeHandle> unsupported_edges;
  double weighted_violation_area = 0.0;  // 1 × overhang area + 100 × area at unsupported minima
  // Ridges (with check_ridges; a ridge makes the part unprintable): sharp convex edges between two
  // downward faces, off the bed, whose own line leans further from vertical than θcrit − 90° and
  // ridge_slack allow. Both faces may be within θcrit while the keel between them is not: each
  // layer's section then reaches out along the ridge over nothing (a slicer prints it as a strand in the air). Edges whose faces' normals differ by less
  // than kRidgeDihedralDeg are left to the face check: that is a tessellated smooth surface. The
  // paper's conditions (and so --tolerance paper) judge faces and vertices only.
  std::vector<Mesh::EdgeHandle> unsupported_ridges;
};

// Faces meeting at less than this dihedral (angle between normals) make no ridge.
constexpr double kRidgeDihedralDeg = 10.0;

// bed: the plane the part rests on, normal = build direction d (pointing into the part).
// theta_crit_deg: the critical protrusion angle (e.g. 135 = 45° overhang from vertical allowed).
PrintabilityReport check_printable(const Mesh& mesh, const Plane& bed, double theta_crit_deg,
                                   const PrintabilityTolerance& tolerance = {});

// The bed plane for build direction d: the lowest plane orthogonal to d touching the mesh.
Plane bed_plane(const Mesh& mesh, const Vec3& build_direction);

}  // namespace splitprint::core
