// The region growth's priority queue: it pops (key, face) in exactly the order a sort by key and
// then face gives, over negative, zero and positive keys with many ties, and hands back each key
// as pushed.

#include "../../core/src/partition/face_queue.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

namespace splitprint::core::partition {
namespace {

using Pair = std::pair<double, int>;

// Pushes all of `entries` interleaved with pops (as a growth does) and returns the popped order.
std::vector<Pair> popped_order(const std::vector<Pair>& entries, std::mt19937& rng) {
  FaceQueue queue;
  std::vector<Pair> popped;
  std::bernoulli_distribution pop_now(0.4);
  for (const auto& [key, face] : entries) {
    queue.push({key, face});
    if (pop_now(rng)) {
      popped.emplace_back(queue.top().key, queue.top().face);
      queue.pop();
    }
  }
  while (!queue.empty()) {
    popped.emplace_back(queue.top().key, queue.top().face);
    queue.pop();
  }
  return popped;
}

TEST(FaceQueue, PopsByKeyThenFace) {
  std::mt19937 rng(7);
  // Few distinct keys, so ties are common, as where several faces share their lowest corner.
  std::vector<double> keys{-1e300, -3.5, -1.0, -std::numeric_limits<double>::denorm_min(), -0.0, 0.0,
                           std::numeric_limits<double>::denorm_min(), 1e-12, 2.0, 2.0000000000000004, 7.25, 1e300};
  std::uniform_real_distribution<double> wide(-200.0, 200.0);
  for (int i = 0; i < 40; ++i) keys.push_back(wide(rng));
  std::uniform_int_distribution<std::size_t> pick(0, keys.size() - 1);
  std::vector<Pair> entries;
  for (int face = 0; face < 5000; ++face) entries.emplace_back(keys[pick(rng)], face);
  std::shuffle(entries.begin(), entries.end(), rng);

  // With pops interleaved, each pop is the least of what was pushed and not yet popped.
  std::vector<Pair> pending;
  std::vector<Pair> expected;
  std::mt19937 replay = rng;
  std::bernoulli_distribution pop_now(0.4);
  auto least = [&] {
    auto it = std::min_element(pending.begin(), pending.end(), [](const Pair& a, const Pair& b) {
      return a.first != b.first ? a.first < b.first : a.second < b.second;
    });
    expected.push_back(*it);
    pending.erase(it);
  };
  for (const Pair& e : entries) {
    pending.push_back(e);
    if (pop_now(replay)) least();
  }
  while (!pending.empty()) least();

  const std::vector<Pair> popped = popped_order(entries, rng);
  ASSERT_EQ(popped.size(), expected.size());
  for (std::size_t i = 0; i < popped.size(); ++i) {
    ASSERT_EQ(popped[i].second, expected[i].second) << "pop " << i;
    ASSERT_EQ(popped[i].first, expected[i].first) << "pop " << i;  // -0 comes back as +0, equal
  }
}

TEST(FaceQueue, KeysComeBackBitForBit) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> wide(-1e6, 1e6);
  for (int i = 0; i < 1000; ++i) {
    const double key = wide(rng);
    FaceQueue queue;
    queue.push({key, i});
    EXPECT_EQ(std::bit_cast<std::uint64_t>(queue.top().key), std::bit_cast<std::uint64_t>(key));
    EXPECT_EQ(queue.top().face, i);
  }
  FaceQueue zero;
  zero.push({-0.0, 3});
  EXPECT_EQ(zero.top().key, 0.0);
  EXPECT_FALSE(std::signbit(zero.top().key));
}

}  // namespace
}  // namespace splitprint::core::partition
