#include "server/link/path_delivery.hpp"

namespace muitare::server {

void PathDelivery::close_current() {
  if (has_ && !answered_) ++counters_.unacknowledged;
}

void PathDelivery::on_new() {
  close_current();
  has_ = true;
  sent_ = answered_ = resend_owed_ = false;
  resends_ = 0;
}

void PathDelivery::on_sent(uint32_t seq, double now_s) {
  if (!has_) return;
  if (!sent_) first_seq_ = seq;
  last_seq_ = seq;
  sent_ = true;
  resend_owed_ = false;
  last_sent_s_ = now_s;
}

void PathDelivery::on_ack(uint32_t seq, Status code) {
  // Sequence numbers only grow per agent (32 bits: no wrap in a run), so an older one is a late or
  // duplicated answer to a superseded path and says nothing about the current one.
  if (!has_ || !sent_ || seq < first_seq_ || seq > last_seq_) {
    ++counters_.stale_acks;
    return;
  }
  if (answered_) {
    ++counters_.duplicate_acks;
    return;
  }
  answered_ = true;
  if (code == Status::kOk) ++counters_.acked;
  else ++counters_.refused;  // a refusal is an answer too: re-sending would be refused again
}

bool PathDelivery::due(double now_s) {
  if (!has_ || answered_) return false;
  if (!sent_ || resend_owed_) return true;
  if (now_s - last_sent_s_ < cfg_.ack_timeout_s) return false;
  if (resends_ >= cfg_.max_resends) return false;
  ++resends_;
  ++counters_.resends;
  resend_owed_ = true;
  return true;
}

}  // namespace muitare::server
