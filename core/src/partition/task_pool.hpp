#pragma once
// Private to the partitioner: worker threads that help a search thread with the independent parts
// of one cut (a tip's region growths, a cut's pieces judged for a build direction, the pairs of
// parts an interface merge tries). The search threads rarely finish together: while one searches
// alone, the other core would otherwise stand idle.

#include <splitprint/core/plane_cut.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace splitprint::core::partition {

class TaskPool {
 public:
  // For `threads` search threads: threads - 1 workers, which help only while fewer searches run.
  explicit TaskPool(int threads);
  ~TaskPool();
  TaskPool(const TaskPool&) = delete;
  TaskPool& operator=(const TaskPool&) = delete;

  // Calls body(i) for every i in [0, n), on the calling thread and on whichever workers are free,
  // and returns when all calls have returned. The calls must be independent of each other; the
  // caller combines their results in index order, so what it computes does not depend on which
  // thread ran what. Rethrows the first exception a call threw. While every core has a search
  // thread, the workers would only take time from them, and the calls stay on the calling thread.
  void for_each_index(std::size_t n, const std::function<void(std::size_t)>& body);

  // Marks a search thread at work for its lifetime (no-op without a pool).
  class Searching {
   public:
    explicit Searching(TaskPool* pool);
    ~Searching();
    Searching(const Searching&) = delete;
    Searching& operator=(const Searching&) = delete;

   private:
    TaskPool* pool_;
  };

 private:
  struct Job;
  void work();

  // How long a worker stays awake for more work while a core is free, and a caller for the
  // helpers to finish its calls.
  static constexpr std::chrono::microseconds kAwake{1000};

  int threads_;
  std::atomic<int> searching_{0};
  std::atomic<std::size_t> queued_{0};  // queue_.size(), readable without the mutex
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::shared_ptr<Job>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

// for_each_index on `pool`, or a plain loop when there is none.
void for_each_index(TaskPool* pool, std::size_t n, const std::function<void(std::size_t)>& body);

// That for_each_index as plane_cut's ParallelFor.
ParallelFor parallel_for(TaskPool* pool);

}  // namespace splitprint::core::partition
