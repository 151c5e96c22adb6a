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
#include <future>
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

  // Runs `task` on one of the pool's search threads, which are started as needed and kept until
  // the pool ends, rather than on a thread started for it: a thread's scratch memory (its
  // thread_local buffers, its malloc arena's pages) then outlives the task, where each fresh thread
  // faulted all of it in again. A task may launch further tasks; a thread is started whenever
  // none is idle, so none waits for another to finish.
  template <typename Task>
  auto launch(Task task) -> std::future<decltype(task())> {
    using Result = decltype(task());
    auto promise = std::make_shared<std::promise<Result>>();
    auto result = promise->get_future();
    // The task's result is handed over only once its thread counts itself idle again, so a caller
    // that waited for it finds that thread free for its next task.
    launch_job([task = std::move(task), promise]() mutable -> std::function<void()> {
      try {
        auto value = std::make_shared<Result>(task());
        return [promise, value] { promise->set_value(std::move(*value)); };
      } catch (...) {
        return [promise, failure = std::current_exception()] { promise->set_exception(failure); };
      }
    });
    return result;
  }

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
  // A launched task: it runs the task and returns the step that hands its result over.
  using LaunchedJob = std::function<std::function<void()>()>;
  void launch_job(LaunchedJob job);
  void search_thread();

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
  // The launched tasks not yet taken, and the search threads; idle_ counts those free to take one
  // (never fewer than the tasks queued).
  std::mutex launch_mutex_;
  std::condition_variable launched_;
  std::deque<LaunchedJob> launch_queue_;
  std::size_t idle_ = 0;
  bool stopping_searches_ = false;
  std::vector<std::thread> search_threads_;
};

// pool->launch(task), or std::async on a thread of its own when there is no pool.
template <typename Task>
auto launch(TaskPool* pool, Task task) -> std::future<decltype(task())> {
  if (pool != nullptr) return pool->launch(std::move(task));
  return std::async(std::launch::async, std::move(task));
}

// for_each_index on `pool`, or a plain loop when there is none.
void for_each_index(TaskPool* pool, std::size_t n, const std::function<void(std::size_t)>& body);

// That for_each_index as plane_cut's ParallelFor.
ParallelFor parallel_for(TaskPool* pool);

}  // namespace splitprint::core::partition
