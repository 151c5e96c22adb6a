#include "task_pool.hpp"

#include <atomic>
#include <chrono>
#include <exception>

namespace splitprint::core::partition {

struct TaskPool::Job {
  const std::function<void(std::size_t)>* body = nullptr;
  std::size_t n = 0;
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::condition_variable finished;
  std::atomic<std::size_t> done{0};  // calls returned, counted under mutex
  std::exception_ptr failure;

  // Takes indices until none is left; the job's owner waits for `done` to reach n.
  void run() {
    for (std::size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1)) {
      std::exception_ptr thrown;
      try {
        (*body)(i);
      } catch (...) {
        thrown = std::current_exception();
      }
      const std::lock_guard lock(mutex);
      if (thrown && !failure) failure = thrown;
      if (done.fetch_add(1, std::memory_order_acq_rel) + 1 == n) finished.notify_all();
    }
  }
};

namespace {

// Waits awake until `stop` holds or `span` has passed.
template <typename Stop>
void wait_awake(std::chrono::microseconds span, Stop stop) {
  const auto until = std::chrono::steady_clock::now() + span;
  while (!stop() && std::chrono::steady_clock::now() < until) {
  }
}

}  // namespace

TaskPool::TaskPool(int threads) : threads_(threads) {
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { work(); });
}

TaskPool::Searching::Searching(TaskPool* pool) : pool_(pool) {
  if (pool_) ++pool_->searching_;
}

TaskPool::Searching::~Searching() {
  if (pool_) --pool_->searching_;
}

TaskPool::~TaskPool() {
  {
    const std::lock_guard lock(launch_mutex_);
    stopping_searches_ = true;
  }
  launched_.notify_all();
  for (std::thread& t : search_threads_) t.join();
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void TaskPool::launch_job(LaunchedJob job) {
  const std::lock_guard lock(launch_mutex_);
  launch_queue_.push_back(std::move(job));
  if (launch_queue_.size() > idle_) {
    ++idle_;  // the new thread, counted idle until it takes a task
    search_threads_.emplace_back([this] { search_thread(); });
  } else {
    launched_.notify_one();
  }
}

void TaskPool::search_thread() {
  std::unique_lock lock(launch_mutex_);
  for (;;) {
    launched_.wait(lock, [&] { return stopping_searches_ || !launch_queue_.empty(); });
    if (launch_queue_.empty()) return;  // stopping, nothing left
    LaunchedJob job = std::move(launch_queue_.front());
    launch_queue_.pop_front();
    --idle_;
    lock.unlock();
    const std::function<void()> hand_over = job();  // never throws: a failure is handed over too
    job = nullptr;
    lock.lock();
    ++idle_;
    lock.unlock();
    hand_over();
    lock.lock();
  }
}

void TaskPool::work() {
  for (;;) {
    // While a core is free, wait up to kAwake awake before sleeping: a sleeping worker took 25-50 µs
    // to start after a notify, a good part of the short steps it helps with (a plane cut's two
    // sides, one cell of a union), and the search hands over the next soon. With every core
    // searching it sleeps at once, so as not to take time from the searches.
    wait_awake(kAwake, [&] {
      return queued_.load(std::memory_order_acquire) > 0 || searching_.load(std::memory_order_relaxed) >= threads_;
    });
    std::shared_ptr<Job> job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, nothing left
      job = std::move(queue_.front());
      queue_.pop_front();
      queued_.store(queue_.size(), std::memory_order_release);
    }
    job->run();
  }
}

void TaskPool::for_each_index(std::size_t n, const std::function<void(std::size_t)>& body) {
  if (n == 0) return;
  if (workers_.empty() || n == 1 || searching_.load() >= threads_) {
    for (std::size_t i = 0; i < n; ++i) body(i);
    return;
  }
  auto job = std::make_shared<Job>();
  job->body = &body;
  job->n = n;
  const std::size_t helpers = std::min(workers_.size(), n - 1);
  {
    const std::lock_guard lock(mutex_);
    for (std::size_t i = 0; i < helpers; ++i) queue_.push_back(job);
    queued_.store(queue_.size(), std::memory_order_release);
  }
  if (helpers == 1) {
    wake_.notify_one();
  } else {
    wake_.notify_all();
  }
  job->run();
  // The helpers' last calls are waited for awake at first too, for the same reason.
  wait_awake(kAwake, [&] { return job->done.load(std::memory_order_acquire) == n; });
  if (job->done.load(std::memory_order_acquire) < n) {
    std::unique_lock lock(job->mutex);
    job->finished.wait(lock, [&] { return job->done.load(std::memory_order_acquire) == n; });
  }
  // A worker that takes the job later finds no index left and drops it; `body` is not touched then.
  if (job->failure) std::rethrow_exception(job->failure);
}

void for_each_index(TaskPool* pool, std::size_t n, const std::function<void(std::size_t)>& body) {
  if (pool != nullptr) {
    pool->for_each_index(n, body);
    return;
  }
  for (std::size_t i = 0; i < n; ++i) body(i);
}

ParallelFor parallel_for(TaskPool* pool) {
  return [pool](std::size_t n, const std::function<void(std::size_t)>& body) { for_each_index(pool, n, body); };
}

}  // namespace splitprint::core::partition
