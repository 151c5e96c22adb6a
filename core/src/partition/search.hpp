#pragma once
// Private to the partitioner: Algorithm 3's randomised recursive search over pieces kept in a cut
// tree (each piece remembers the piece and cut it came from, for the post-processing merge).

#include "procedures.hpp"

#include <splitprint/core/partition.hpp>

#include <atomic>
#include <memory>
#include <vector>

namespace splitprint::core::partition {

struct Node;
using NodePtr = std::shared_ptr<const Node>;

struct Node {
  Mesh mesh;
  std::optional<Vec3> build_direction;  // set when the piece is printable (and fits) that way
  double volume = 0.0;
  NodePtr parent;                       // the piece this was cut from (null for the input's pieces)
  Plane cut;                            // the plane that cut `parent`
  int cut_id = -1;                      // which cut of `parent` made it (siblings share it)
  int extracted_side = 0;               // +1/-1: the extracted piece of that cut; 0: a remainder
  int sibling_count = 0;                // pieces that cut made (this one included)
  bool printable() const { return build_direction.has_value(); }
};

// Everything a search thread reads; shared, never written.
struct SearchSettings {
  ProcedureContext ctx;
  SearchParameters params;
  BuildVolume bed;
  int cut_budget = 1000;  // this thread's share
};

// Counters the threads publish and the controlling thread reads.
struct SearchMonitor {
  std::atomic<int> cuts{0};
  std::atomic<int> best_parts{0};  // fewest parts found by any thread so far (0: none yet)
  std::atomic<bool> cancelled{false};
};

// A piece judged for printability: the hinted direction first, then find_build_direction.
std::shared_ptr<Node> make_node(Mesh mesh, std::optional<Vec3> hint, const SearchSettings& settings);

// Runs Algorithm 3 (restarting while budget remains and no solution is known). Returns the best
// partition found (empty if none) and adds the cuts it made to `cuts_done`.
std::vector<NodePtr> run_search(const std::vector<NodePtr>& roots, const SearchSettings& settings, Rng& rng,
                                SearchMonitor& monitor, int& cuts_done);

// §4.5: replaces sibling leaves by their parent where the parent prints from one of their
// directions, and moves extracted pieces' cut planes back by `retraction` where every resulting
// piece still prints. Returns the new leaves and adds the cuts made to `cuts_done`.
std::vector<NodePtr> post_process(std::vector<NodePtr> leaves, const SearchSettings& settings, double retraction,
                                  int& cuts_done);

}  // namespace splitprint::core::partition
