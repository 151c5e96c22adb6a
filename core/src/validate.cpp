#include <splitprint/core/errors.hpp>
#include <splitprint/core/mesh_io.hpp>
#include <splitprint/core/validate.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "mesh_readers.hpp"
#include "soup_topology.hpp"

namespace splitprint::core {
namespace {

using detail::EdgeUse;
using detail::UnionFind;

std::string counted(std::size_t n, const std::string& singular, const std::string& plural) {
  return std::to_string(n) + " " + (n == 1 ? singular : plural);
}

std::array<int, 3> sorted_triangle(std::array<int, 3> t) {
  std::sort(t.begin(), t.end());
  return t;
}

// Flags every triangle after the first with the same three vertices (in any order).
std::vector<char> later_duplicates(const TriangleSoup& soup, const std::vector<char>& candidate) {
  std::vector<int> order;
  order.reserve(soup.triangles.size());
  for (std::size_t t = 0; t < soup.triangles.size(); ++t)
    if (candidate[t]) order.push_back(static_cast<int>(t));
  std::vector<std::array<int, 3>> keys(soup.triangles.size());
  for (int t : order) keys[t] = sorted_triangle(soup.triangles[t]);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return keys[a] < keys[b]; });
  std::vector<char> duplicate(soup.triangles.size(), 0);
  for (std::size_t i = 1; i < order.size(); ++i)
    if (keys[order[i]] == keys[order[i - 1]]) duplicate[order[i]] = 1;
  return duplicate;
}

// A vertex is manifold when the far edges of its triangles form one chain (its fan is one disc,
// closed or open); several chains mean surface sheets meeting at that point.
std::size_t count_non_manifold_vertices(const TriangleSoup& soup, const std::vector<char>& use_triangle) {
  const std::size_t n = soup.vertices.size();
  std::vector<int> start(n + 1, 0);
  for (std::size_t t = 0; t < soup.triangles.size(); ++t)
    if (use_triangle[t])
      for (int v : soup.triangles[t]) ++start[v + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<int> fill(start.begin(), start.end() - 1);
  std::vector<int> incident(start[n]);
  for (std::size_t t = 0; t < soup.triangles.size(); ++t)
    if (use_triangle[t])
      for (int v : soup.triangles[t]) incident[fill[v]++] = static_cast<int>(t);

  std::size_t count = 0;
  std::vector<int> link;
  for (std::size_t v = 0; v < n; ++v) {
    if (start[v + 1] - start[v] < 2) continue;
    link.clear();
    for (int i = start[v]; i < start[v + 1]; ++i)
      for (int w : soup.triangles[incident[i]])
        if (w != static_cast<int>(v)) link.push_back(w);
    std::sort(link.begin(), link.end());
    link.erase(std::unique(link.begin(), link.end()), link.end());
    const auto local = [&](int w) {
      return static_cast<int>(std::lower_bound(link.begin(), link.end(), w) - link.begin());
    };
    UnionFind chains(link.size());
    for (int i = start[v]; i < start[v + 1]; ++i) {
      int far[2];
      int k = 0;
      for (int w : soup.triangles[incident[i]])
        if (w != static_cast<int>(v)) far[k++] = w;
      chains.unite(local(far[0]), local(far[1]));
    }
    for (std::size_t i = 1; i < link.size(); ++i) {
      if (chains.find(static_cast<int>(i)) != chains.find(0)) {
        ++count;
        break;
      }
    }
  }
  return count;
}

// Exactly coincident vertices are one point of the solid whatever the file's indexing says.
void weld_identical(TriangleSoup& soup) {
  TriangleSoup welded;
  welded.vertices.reserve(soup.vertices.size());
  detail::CornerWelder welder(welded);
  std::vector<int> map(soup.vertices.size());
  for (std::size_t v = 0; v < soup.vertices.size(); ++v) {
    const Vec3& p = soup.vertices[v];
    if (p.allFinite()) {
      map[v] = welder.vertex(p);
    } else {
      map[v] = static_cast<int>(welded.vertices.size());
      welded.vertices.push_back(p);
    }
  }
  for (auto& t : soup.triangles)
    for (int& i : t) i = map[i];
  soup.vertices = std::move(welded.vertices);
}

void drop_unreferenced_vertices(TriangleSoup& soup) {
  std::vector<int> map(soup.vertices.size(), -1);
  for (const auto& t : soup.triangles)
    for (int i : t) map[i] = 0;
  std::vector<Vec3> kept;
  kept.reserve(soup.vertices.size());
  for (std::size_t v = 0; v < soup.vertices.size(); ++v) {
    if (map[v] < 0) continue;
    map[v] = static_cast<int>(kept.size());
    kept.push_back(soup.vertices[v]);
  }
  for (auto& t : soup.triangles)
    for (int& i : t) i = map[i];
  soup.vertices = std::move(kept);
}

}  // namespace

ValidationReport validate(const TriangleSoup& soup) {
  ValidationReport report;
  report.vertices = soup.vertices.size();
  report.triangles = soup.triangles.size();
  report.bounds = {Vec3::Constant(std::numeric_limits<double>::infinity()),
                   Vec3::Constant(-std::numeric_limits<double>::infinity())};
  for (const Vec3& p : soup.vertices) {
    if (!p.allFinite()) {
      ++report.non_finite_vertices;
      continue;
    }
    report.bounds.min = report.bounds.min.cwiseMin(p);
    report.bounds.max = report.bounds.max.cwiseMax(p);
  }

  // Triangles with bad indices or a repeated vertex have no edges to speak of; they are counted
  // and left out of the topology, as are the second and later copies of a duplicate.
  const int n = static_cast<int>(soup.vertices.size());
  const double area_limit = detail::degenerate_area_limit(soup);
  std::vector<char> topological(soup.triangles.size(), 1);
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    const auto& tri = soup.triangles[t];
    const auto bad = static_cast<std::size_t>(std::count_if(tri.begin(), tri.end(), [n](int i) { return i < 0 || i >= n; }));
    if (bad > 0) {
      report.out_of_range_indices += bad;
      topological[t] = 0;
    } else if (detail::has_repeated_index(tri)) {
      ++report.degenerate_triangles;
      topological[t] = 0;
    } else if (detail::triangle_area(soup, tri) <= area_limit) {
      ++report.degenerate_triangles;  // a NaN area is not <= anything: non-finite ones are counted above
    }
  }
  const std::vector<char> duplicate = later_duplicates(soup, topological);
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    if (duplicate[t]) {
      ++report.duplicate_triangles;
      topological[t] = 0;
    }
  }

  const std::vector<EdgeUse> uses = detail::sorted_edge_uses(soup, topological);
  detail::for_each_edge(uses, [&](std::size_t first, std::size_t last) {
    const std::size_t k = last - first;
    if (k == 1) ++report.boundary_edges;
    else if (k > 2) ++report.non_manifold_edges;
    else if (uses[first].forward == uses[first + 1].forward) ++report.inconsistent_edges;
  });
  report.non_manifold_vertices = count_non_manifold_vertices(soup, topological);

  UnionFind pieces(soup.vertices.size());
  std::vector<char> referenced(soup.vertices.size(), 0);
  // Against the vertex centroid, not the origin, so far-off models keep their volume's precision.
  Vec3 centre = Vec3::Zero();
  std::size_t finite = 0;
  for (const Vec3& p : soup.vertices)
    if (p.allFinite()) centre += p, ++finite;
  if (finite > 0) centre /= static_cast<double>(finite);
  double six_volume = 0.0;
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    if (!topological[t]) continue;
    const auto& tri = soup.triangles[t];
    for (int v : tri) referenced[v] = 1;
    pieces.unite(tri[0], tri[1]);
    pieces.unite(tri[0], tri[2]);
    const Vec3 a = soup.vertices[tri[0]] - centre;
    six_volume += a.dot((soup.vertices[tri[1]] - centre).cross(soup.vertices[tri[2]] - centre));
  }
  for (std::size_t v = 0; v < soup.vertices.size(); ++v)
    if (referenced[v] && pieces.find(static_cast<int>(v)) == static_cast<int>(v)) ++report.components;
  report.signed_volume = six_volume / 6.0;
  return report;
}

std::string extent_problem(const BoundingBox& bounds) {
  std::ostringstream line;
  const double reach = std::max(bounds.min.cwiseAbs().maxCoeff(), bounds.max.cwiseAbs().maxCoeff());
  const double longest = bounds.longest_side();
  // Written so that NaN fails each test.
  if (!(reach <= kMaxCoordinateMm)) {
    line << "coordinates reach " << reach << " mm, beyond the " << kMaxCoordinateMm << " mm splitprint handles";
  } else if (!(longest >= kMinLongestSideMm)) {
    line << "its longest side is " << longest << " mm, below the " << kMinLongestSideMm << " mm splitprint handles";
  }
  return line.str();
}

bool ValidationReport::ok() const { return problems().empty(); }

std::vector<std::string> ValidationReport::problems() const {
  std::vector<std::string> out;
  if (triangles == 0) out.push_back("no triangles");
  if (non_finite_vertices)
    out.push_back(counted(non_finite_vertices, "vertex", "vertices") + " with a non-finite (NaN or infinite) coordinate");
  if (out_of_range_indices)
    out.push_back(counted(out_of_range_indices, "triangle corner refers", "triangle corners refer") +
                  " to a vertex that does not exist");
  if (degenerate_triangles)
    out.push_back(counted(degenerate_triangles, "degenerate triangle", "degenerate triangles") +
                  " (zero area or a repeated vertex)");
  if (duplicate_triangles)
    out.push_back(counted(duplicate_triangles, "duplicate triangle", "duplicate triangles") +
                  " (the same three vertices as another)");
  if (boundary_edges)
    out.push_back(counted(boundary_edges, "boundary edge", "boundary edges") + " (the mesh is open)");
  if (non_manifold_edges)
    out.push_back(counted(non_manifold_edges, "non-manifold edge", "non-manifold edges") +
                  " (shared by more than two triangles)");
  if (non_manifold_vertices)
    out.push_back(counted(non_manifold_vertices, "non-manifold vertex", "non-manifold vertices") +
                  " (surface sheets touching at a single point)");
  if (inconsistent_edges)
    out.push_back(counted(inconsistent_edges, "edge", "edges") +
                  " with inconsistent orientation (both triangles run it the same way)");
  std::string extent = triangles > 0 && non_finite_vertices == 0 ? extent_problem(bounds) : std::string();
  if (!extent.empty()) out.push_back(extent);
  // The volume's sign means something only for a closed, consistently oriented surface of a size
  // whose volume can be computed.
  if (triangles > 0 && boundary_edges == 0 && inconsistent_edges == 0 && non_finite_vertices == 0 && extent.empty() &&
      !(signed_volume > 0.0)) {
    std::ostringstream line;
    line << "the mesh is inside out (signed volume " << signed_volume << ")";
    out.push_back(line.str());
  }
  return out;
}

std::vector<std::string> RepairLog::lines() const {
  std::vector<std::string> out;
  if (welded_vertices)
    out.push_back("welded " + counted(welded_vertices, "coincident vertex", "coincident vertices") + " into their neighbours");
  if (dropped_degenerate)
    out.push_back("dropped " + counted(dropped_degenerate, "degenerate triangle", "degenerate triangles"));
  if (dropped_duplicate)
    out.push_back("dropped " + counted(dropped_duplicate, "duplicate triangle", "duplicate triangles"));
  if (flipped_triangles)
    out.push_back("flipped " + counted(flipped_triangles, "triangle", "triangles") + " to agree with their neighbours");
  if (flipped_components)
    out.push_back("turned " + counted(flipped_components, "inside-out component", "inside-out components") + " outward");
  return out;
}

LoadedMesh load_mesh(const std::filesystem::path& path, const LoadOptions& options) {
  TriangleSoup soup = read_soup(path);
  weld_identical(soup);
  LoadedMesh loaded;
  if (options.repair) loaded.repairs = repair(soup);
  drop_unreferenced_vertices(soup);
  loaded.report = validate(soup);
  if (!loaded.report.ok()) {
    std::string message = path.string() + " is not a valid solid:";
    const auto problems = loaded.report.problems();
    for (std::size_t i = 0; i < problems.size(); ++i) message += (i ? "; " : " ") + problems[i];
    throw InvalidMesh(message);
  }
  try {
    loaded.mesh = mesh_from_soup(soup);
  } catch (const InvalidMesh& e) {
    throw InvalidMesh(path.string() + ": " + e.what());
  }
  return loaded;
}

}  // namespace splitprint::core
