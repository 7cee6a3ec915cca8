#include "server/cli/metered_port.hpp"

#include "shared/protocol/messages.hpp"

namespace muitare::server::cli {

void MeteredPort::count(const can::Frame& frame) {
  // Worst-case stuffing: an upper bound, and cheap enough to run on every frame.
  traffic_.bus_ns += bus::frame_duration_ns(frame, rates_, bus::StuffingModel::kWorstCase);
  protocol::CanId id;
  if (protocol::decode_id(frame, id) != Status::kOk) {
    ++traffic_.frames_not_catalog;
    return;
  }
  ++traffic_.frames_from[id.src];
  traffic_.payload_bytes_from[id.src] += frame.len;
  if (id.src != protocol::kServerNode && !protocol::is_agent(id.src) && !protocol::is_drive(id.src))
    ++traffic_.frames_unknown_node;
}

can::SendResult MeteredPort::send(const can::Frame& frame, TimeUs deadline_us) {
  const can::SendResult r = inner_.send(frame, deadline_us);
  if (r == can::SendResult::kSent) count(frame);
  return r;
}

can::ReceiveResult MeteredPort::receive(can::Frame& out, TimeUs* timestamp_us) {
  const can::ReceiveResult r = inner_.receive(out, timestamp_us);
  if (r == can::ReceiveResult::kFrame) count(out);
  return r;
}

}  // namespace muitare::server::cli
