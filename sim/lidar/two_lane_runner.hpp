// Runs a job on two lanes at once: the calling thread and one persistent helper thread (the machine has
// two cores). Used to cast lidar rays in parallel; ray casting is pure, so results do not depend on
// the split and runs stay bit-identical. Set lanes = 1 to run everything on the caller.
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

namespace muitare::sim {

class TwoLaneRunner {
 public:
  explicit TwoLaneRunner(bool use_helper);
  ~TwoLaneRunner();
  TwoLaneRunner(const TwoLaneRunner&) = delete;
  TwoLaneRunner& operator=(const TwoLaneRunner&) = delete;

  // Calls job(0) on the caller and job(1) on the helper (or both on the caller), returns when both end.
  void run(const std::function<void(int lane)>& job);
  bool parallel() const { return helper_.joinable(); }

 private:
  void helper_loop();
  std::thread helper_;
  std::mutex mutex_;
  std::condition_variable cv_;
  const std::function<void(int)>* job_ = nullptr;
  unsigned long generation_ = 0, done_generation_ = 0;
  bool stop_ = false;
};

}  // namespace muitare::sim
