// Worker threads for many attempts at once (mmagents.runtimes.compiled.CorePool): worker w
// runs each task it takes with the w-th executor (a Team, a World of its own), and the
// tasks come back in the order they finish. The caller is a worker too, the last: while no
// task is done for it to take back, it runs a waiting one itself. Nothing here touches
// Python: the tasks are made and unmade by the caller, with the GIL held.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace mmagents {

template <class Task>
class Workers {
 public:
  // A task done: the task, and what it threw (or nothing).
  using Done = std::pair<std::unique_ptr<Task>, std::exception_ptr>;
  using Run = std::function<void(size_t, Task&)>;

  // `threads` workers of their own, and the caller (worker `threads`).
  Workers(size_t threads, Run run) : run_(std::move(run)) {
    try {
      for (size_t w = 0; w < threads; ++w) threads_.emplace_back([this, w] { work(w); });
    } catch (...) {  // a thread not started: those that were, stopped and joined
      stop();
      throw;
    }
  }
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;
  ~Workers() { stop(); }

  // A task for the first worker free.
  void give(std::unique_ptr<Task> task) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      waiting_.push_back(std::move(task));
      ++pending_;
    }
    work_.notify_one();
  }

  // The tasks given and not yet taken back.
  size_t pending() {
    std::lock_guard<std::mutex> lock(mutex_);
    return pending_;
  }

  // The next task done, or else the next waiting, run here (the caller has made sure one
  // is pending); else, the next task done, waited for.
  Done take() {
    std::unique_lock<std::mutex> lock(mutex_);
    if (done_.empty() && !waiting_.empty()) {
      std::unique_ptr<Task> task = std::move(waiting_.front());
      waiting_.pop_front();
      --pending_;
      lock.unlock();
      std::exception_ptr error = run(threads_.size(), *task);
      return {std::move(task), error};
    }
    done_cv_.wait(lock, [this] { return !done_.empty(); });
    Done done = std::move(done_.front());
    done_.pop_front();
    --pending_;
    return done;
  }

  // The workers stopped (each after its task in hand) and joined. The tasks not taken
  // stay, unmade, until this object is.
  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    work_.notify_all();
    for (std::thread& thread : threads_)
      if (thread.joinable()) thread.join();
  }

 private:
  void work(size_t w) {
    for (;;) {
      std::unique_ptr<Task> task;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        work_.wait(lock, [this] { return stopping_ || !waiting_.empty(); });
        if (stopping_) return;
        task = std::move(waiting_.front());
        waiting_.pop_front();
      }
      std::exception_ptr error = run(w, *task);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        done_.emplace_back(std::move(task), error);
      }
      done_cv_.notify_one();
    }
  }

  // The task run by worker w; what it threw, or nothing.
  std::exception_ptr run(size_t w, Task& task) {
    try {
      run_(w, task);
    } catch (...) {
      return std::current_exception();
    }
    return nullptr;
  }

  Run run_;
  std::mutex mutex_;
  std::condition_variable work_, done_cv_;
  std::deque<std::unique_ptr<Task>> waiting_;
  std::deque<Done> done_;
  size_t pending_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> threads_;  // last: started once the rest is made
};

}  // namespace mmagents
