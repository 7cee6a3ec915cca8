#include "sim/lidar/two_lane_runner.hpp"

namespace muitare::sim {

TwoLaneRunner::TwoLaneRunner(bool use_helper) {
  if (use_helper) helper_ = std::thread([this] { helper_loop(); });
}

TwoLaneRunner::~TwoLaneRunner() {
  if (!helper_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  helper_.join();
}

void TwoLaneRunner::run(const std::function<void(int)>& job) {
  if (!helper_.joinable()) {
    job(0);
    job(1);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = &job;
    ++generation_;
  }
  cv_.notify_all();
  job(0);
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [&] { return done_generation_ == generation_; });
  job_ = nullptr;
}

void TwoLaneRunner::helper_loop() {
  unsigned long seen = 0;
  while (true) {
    const std::function<void(int)>* job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      job = job_;
    }
    (*job)(1);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_generation_ = seen;
    }
    cv_.notify_all();
  }
}

}  // namespace muitare::sim
