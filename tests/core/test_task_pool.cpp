// The partitioner's task pool: every index once, the first exception back to the caller, and its
// worker only where a core has no search thread; launched tasks on threads it keeps.

#include "../../core/src/partition/task_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace splitprint::core::partition {
namespace {

TEST(TaskPool, CallsEveryIndexOnce) {
  TaskPool pool(2);
  std::vector<std::atomic<int>> calls(1000);
  pool.for_each_index(calls.size(), [&](std::size_t i) { ++calls[i]; });
  for (const auto& c : calls) EXPECT_EQ(c.load(), 1);
  pool.for_each_index(0, [](std::size_t) { FAIL() << "no index to call"; });
}

TEST(TaskPool, RethrowsWhatACallThrew) {
  TaskPool pool(2);
  std::atomic<int> calls{0};
  EXPECT_THROW(pool.for_each_index(50,
                                   [&](std::size_t i) {
                                     ++calls;
                                     if (i == 17) throw std::runtime_error("index 17");
                                   }),
               std::runtime_error);
  EXPECT_EQ(calls.load(), 50);  // the others still ran; the caller waited for them
}

// Two calls that each wait for the other to start can only finish on two threads.
TEST(TaskPool, ItsWorkerHelpsWhileACoreHasNoSearch) {
  TaskPool pool(2);
  const TaskPool::Searching one(&pool);  // one search of two: a core is free
  std::mutex mutex;
  std::condition_variable both;
  int started = 0;
  std::set<std::thread::id> threads;
  pool.for_each_index(2, [&](std::size_t) {
    std::unique_lock lock(mutex);
    threads.insert(std::this_thread::get_id());
    ++started;
    both.notify_all();
    both.wait_for(lock, std::chrono::seconds(10), [&] { return started == 2; });
  });
  EXPECT_EQ(started, 2);
  EXPECT_EQ(threads.size(), 2u);
}

// The caller waits awake for a while, then asleep: a helper's call that outlasts that still counts,
// and what it throws still reaches the caller.
TEST(TaskPool, TheCallerWaitsForAHelperThatOutlastsItsWaitAwake) {
  TaskPool pool(2);
  const TaskPool::Searching one(&pool);
  for (const auto helper_takes : {std::chrono::milliseconds(0), std::chrono::milliseconds(30)}) {
    std::mutex mutex;
    std::condition_variable started;
    bool helper_started = false;
    std::atomic<bool> helper_returned{false};
    const std::thread::id caller = std::this_thread::get_id();
    auto body = [&](std::size_t) {
      std::unique_lock lock(mutex);
      if (std::this_thread::get_id() == caller) {
        // Hold the other index back from the caller until the worker has it.
        started.wait_for(lock, std::chrono::seconds(10), [&] { return helper_started; });
        return;
      }
      helper_started = true;
      started.notify_all();
      lock.unlock();
      std::this_thread::sleep_for(helper_takes);
      helper_returned = true;
      throw std::runtime_error("from the helper");
    };
    EXPECT_THROW(pool.for_each_index(2, body), std::runtime_error);
    EXPECT_TRUE(helper_returned.load());
  }
}

TEST(TaskPool, KeepsToTheCallerWhileEveryCoreHasASearch) {
  TaskPool pool(2);
  const TaskPool::Searching one(&pool), two(&pool);
  std::set<std::thread::id> threads;
  pool.for_each_index(200, [&](std::size_t) { threads.insert(std::this_thread::get_id()); });  // one thread: no lock
  ASSERT_EQ(threads.size(), 1u);
  EXPECT_EQ(*threads.begin(), std::this_thread::get_id());
}

// Launched tasks: each result and exception reaches its future, a task that launches another and
// waits for it gets a thread for it, and a thread whose task ended takes the next one.
TEST(TaskPool, LaunchedTasksRunOnThreadsItKeeps) {
  TaskPool pool(2);
  auto answer = pool.launch([] { return 42; });
  EXPECT_EQ(answer.get(), 42);
  auto failing = pool.launch([]() -> int { throw std::runtime_error("launched"); });
  EXPECT_THROW(failing.get(), std::runtime_error);

  // Two tasks waiting for each other can only finish on two threads, both started on demand.
  std::mutex mutex;
  std::condition_variable both;
  int started = 0;
  auto meet = [&] {
    std::unique_lock lock(mutex);
    ++started;
    both.notify_all();
    return both.wait_for(lock, std::chrono::seconds(10), [&] { return started == 2; });
  };
  auto outer = pool.launch([&] {
    auto inner = pool.launch(meet);
    const bool met = meet();
    return met && inner.get();
  });
  EXPECT_TRUE(outer.get());

  // One task at a time: each runs on one of the two threads started above (a result is handed over
  // once its thread is free again).
  std::set<std::thread::id> seen;
  for (int i = 0; i < 20; ++i) seen.insert(pool.launch([] { return std::this_thread::get_id(); }).get());
  EXPECT_LE(seen.size(), 2u);
  EXPECT_EQ(seen.count(std::this_thread::get_id()), 0u);

  // Without a pool, a thread of its own.
  EXPECT_NE(launch(nullptr, [] { return std::this_thread::get_id(); }).get(), std::this_thread::get_id());
}

TEST(TaskPool, WithoutAPoolALoop) {
  std::vector<std::size_t> order;
  for_each_index(nullptr, 5, [&](std::size_t i) { order.push_back(i); });
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  TaskPool single(1);  // one thread: no worker
  order.clear();
  single.for_each_index(3, [&](std::size_t i) { order.push_back(i); });
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 1, 2}));
}

}  // namespace
}  // namespace splitprint::core::partition
