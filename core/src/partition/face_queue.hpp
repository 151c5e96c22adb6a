#pragma once
// Private to the region growth: its priority queue of faces, by key and then by face index, so the
// order in which a growth visits faces is fixed.

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace splitprint::core::partition {

// A 4-ary min-heap of (key, face) packed into one unsigned 128-bit integer each: the key's bits
// mapped to an order-preserving integer above, the face below. A growth pops thousands of faces
// and each pop walks the heap's height in a chain of dependent compares, so those compares are the
// cost: one integer compare of the packed entries instead of two double compares and an int one,
// and half the height with four children, made tip extraction 1.3-1.4x faster
// (docs/BENCHMARKS.md). The order is the same: keys are finite and faces non-negative.
class FaceQueue {
 public:
  struct Entry {
    double key;
    int face;
  };

  bool empty() const { return heap_.empty(); }
  Entry top() const { return unpack(heap_.front()); }

  void push(const Entry& e) {
    heap_.push_back(pack(e));
    sift_up(heap_.size() - 1, heap_.back());
  }

  void pop() {
    const Packed last = heap_.back();
    heap_.pop_back();
    const std::size_t n = heap_.size();
    if (n == 0) return;
    // Floyd's pop: the hole goes down to a leaf along the smallest children, then `last` rises.
    // The smallest of four is picked without a branch: which child it is cannot be predicted.
    std::size_t hole = 0;
    for (std::size_t first = 1; first < n; first = kArity * hole + 1) {
      std::size_t smallest = first;
      const std::size_t end = std::min(first + kArity, n);
      for (std::size_t c = first + 1; c < end; ++c) smallest = heap_[c] < heap_[smallest] ? c : smallest;
      heap_[hole] = heap_[smallest];
      hole = smallest;
    }
    sift_up(hole, last);
  }

 private:
  __extension__ typedef unsigned __int128 Packed;
  static constexpr std::size_t kArity = 4;
  static constexpr std::uint64_t kSign = std::uint64_t{1} << 63;

  // Negative doubles order the other way round as integers, so their bits are flipped; positive
  // ones go above them. -0 becomes +0, which it equals.
  static Packed pack(const Entry& e) {
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(e.key == 0.0 ? 0.0 : e.key);
    const std::uint64_t ordered = (bits & kSign) != 0 ? ~bits : bits | kSign;
    return static_cast<Packed>(ordered) << 64 | static_cast<std::uint32_t>(e.face);
  }
  static Entry unpack(Packed p) {
    const auto ordered = static_cast<std::uint64_t>(p >> 64);
    const std::uint64_t bits = (ordered & kSign) != 0 ? ordered & ~kSign : ~ordered;
    return {std::bit_cast<double>(bits), static_cast<int>(static_cast<std::uint32_t>(p))};
  }

  void sift_up(std::size_t hole, Packed e) {
    while (hole > 0) {
      const std::size_t parent = (hole - 1) / kArity;
      if (!(e < heap_[parent])) break;
      heap_[hole] = heap_[parent];
      hole = parent;
    }
    heap_[hole] = e;
  }

  std::vector<Packed> heap_;
};

}  // namespace splitprint::core::partition
