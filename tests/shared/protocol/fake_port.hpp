// A can::Port for tests: records what is sent, can refuse (no space) or fail, and can be read back.
#pragma once

#include <deque>
#include <vector>

#include "shared/can/can_port.hpp"

namespace muitare::protocol::test {

class FakePort final : public can::Port {
 public:
  can::SendResult send(const can::Frame& f, TimeUs) override {
    if (fail) {
      ++counters_.errors;
      return can::SendResult::kError;
    }
    if (refuse || (capacity >= 0 && static_cast<int>(sent.size()) >= capacity)) {
      ++counters_.tx_overflows;
      return can::SendResult::kNoSpace;
    }
    sent.push_back(f);
    ++counters_.tx_frames;
    return can::SendResult::kSent;
  }
  can::ReceiveResult receive(can::Frame& out, TimeUs*) override {
    if (inbox.empty()) return can::ReceiveResult::kEmpty;
    out = inbox.front();
    inbox.pop_front();
    return can::ReceiveResult::kFrame;
  }
  const can::PortCounters& counters() const override { return counters_; }

  // Frames sent since the last take(), and forgets them.
  std::vector<can::Frame> take() {
    std::vector<can::Frame> out;
    out.swap(sent);
    return out;
  }

  bool refuse = false;  // every send returns kNoSpace
  bool fail = false;    // every send returns kError
  int capacity = -1;    // >= 0: refuse once this many frames wait in `sent`
  std::vector<can::Frame> sent;
  std::deque<can::Frame> inbox;

 private:
  can::PortCounters counters_;
};

}  // namespace muitare::protocol::test
