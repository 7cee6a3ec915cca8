// The cannelloni wire format (https://github.com/mguentner/cannelloni, doc/udp_format.md "UDP/SCTP
// Format version 2" and doc/tcp_protocol.md "TCP Protocol version 1", as in cannelloni 2.1.x).
// Pure: bytes in, frames and a result out; no sockets, no clock.
//
// UDP datagram = header + frames, everything big-endian:
//   version (1 byte, = 2) | op code (1, DATA = 0) | sequence number (1) | frame count (2)
// each frame:
//   can_id (4, the Linux can_id with its EFF/RTR/ERR flag bits) | len (1; bit 7 set = CAN FD) |
//   flags (1, CAN FD only: BRS, ESI) | data (len & 0x7f bytes; none for a remote (RTR) frame)
// TCP: each side first sends the 12 bytes "CANNELLONIv1" (no terminator), then frames back to back in
// the same per-frame encoding, without a header.
#pragma once

#include <cstddef>
#include <cstdint>

#include "shared/can/can_frame.hpp"

namespace muitare::canbridge {

inline constexpr uint8_t kCannelloniVersion = 2;
inline constexpr uint8_t kOpData = 0;  // cannelloni's op codes: DATA, ACK, NACK (only DATA is used)
inline constexpr size_t kHeaderSize = 5;
inline constexpr uint8_t kFdLenFlag = 0x80;  // cannelloni's CANFD_FRAME: set in len for a CAN FD frame
inline constexpr size_t kFrameBaseSize = 5;  // can_id + len
inline constexpr size_t kMaxEncodedFrame = kFrameBaseSize + 1 + CANFD_MAX_DLEN;  // 70
// cannelloni's UDP payload (1500-byte Ethernet MTU minus IPv4 and UDP headers); it receives into a
// 1500-byte buffer, so a larger datagram would be cut there.
inline constexpr size_t kDefaultMaxDatagram = 1472;
inline constexpr size_t kMaxDatagram = 65507;  // the largest IPv4 UDP payload
// At most this many frames fit into the largest datagram (5 bytes each, classic, empty).
inline constexpr size_t kMaxFramesPerDatagram = (kMaxDatagram - kHeaderSize) / kFrameBaseSize;

inline constexpr char kTcpHello[] = "CANNELLONIv1";
inline constexpr size_t kTcpHelloSize = sizeof(kTcpHello) - 1;  // 12, sent without the terminator

// Why a datagram (or a TCP stream) was refused. A refused datagram delivers no frame at all.
enum class DecodeError : uint8_t {
  kNone = 0,
  kTruncatedHeader,  // shorter than the 5-byte header
  kWrongVersion,     // version byte is not 2
  kWrongOpCode,      // not DATA
  kTruncatedFrame,   // the count promises more frames (or bytes) than the datagram holds
  kBadLength,        // classic len > 8, FD len > 64 or not a CAN FD length, RTR in CAN FD
  kBadIdentifier,    // error-frame flag, or an 11-bit identifier above 0x7FF
  kTrailingBytes,    // bytes left after the last counted frame
  kTooManyFrames,    // more frames than the caller's output holds
  kBadHello,         // TCP: the peer did not start with "CANNELLONIv1"
  kCount_,
};
const char* to_string(DecodeError e);
inline constexpr size_t kDecodeErrorCount = static_cast<size_t>(DecodeError::kCount_);

// Bytes one frame takes on the wire.
size_t encoded_frame_size(const can::Frame& frame);
// Writes one frame at `out` (room for kMaxEncodedFrame bytes); returns the bytes written. The frame
// must be valid (bus::frame_is_valid): the bridge only encodes what a bus handed it.
size_t encode_frame(const can::Frame& frame, uint8_t* out);

// Builds one datagram in a caller's buffer.
class DatagramBuilder {
 public:
  // `buffer` holds `capacity` bytes (kHeaderSize < capacity <= kMaxDatagram).
  DatagramBuilder(uint8_t* buffer, size_t capacity) : buffer_(buffer), capacity_(capacity) { reset(0); }
  void reset(uint8_t sequence);
  // False (nothing written) when the frame does not fit any more.
  bool add(const can::Frame& frame);
  bool fits(const can::Frame& frame) const { return size_ + encoded_frame_size(frame) <= capacity_; }
  uint16_t count() const { return count_; }
  bool empty() const { return count_ == 0; }
  size_t size() const { return size_; }  // bytes of the datagram so far (header included)
  const uint8_t* data() const { return buffer_; }

 private:
  uint8_t* buffer_;
  size_t capacity_;
  size_t size_ = 0;
  uint16_t count_ = 0;
};

struct DatagramResult {
  DecodeError error = DecodeError::kNone;
  uint8_t sequence = 0;
  uint16_t count = 0;  // frames written to the output (0 on error)
};

// Decodes one datagram into out[0 .. count). Validates everything before reporting success; on error
// the output holds no meaningful frame. Decoded frames are valid for bus::frame_is_valid; a CAN FD
// frame gets CANFD_FDF in its flags (the project's FD marker) whether or not the sender set it.
DatagramResult decode_datagram(const uint8_t* bytes, size_t size, can::Frame* out, size_t out_capacity);

// The TCP byte stream, decoded incrementally (bytes may arrive split anywhere).
class TcpStreamDecoder {
 public:
  enum class Feed : uint8_t { kFrame, kNeedMore, kError };
  // Consumes bytes from [data, data+size): stops after one complete frame (kFrame, `out` filled),
  // when the input is used up (kNeedMore) or at the first error (kError, error() says which; the
  // stream cannot be resynchronised: close it). `consumed` tells how many bytes were used.
  Feed feed(const uint8_t* data, size_t size, size_t& consumed, can::Frame& out);
  void reset();  // a new connection: expect the hello again
  bool hello_done() const { return hello_done_; }
  DecodeError error() const { return error_; }

 private:
  bool hello_done_ = false;
  DecodeError error_ = DecodeError::kNone;
  uint8_t buffer_[kMaxEncodedFrame] = {};
  size_t have_ = 0;                // bytes of the current item (hello or frame) in buffer_
  size_t need_ = kFrameBaseSize;   // bytes the current frame needs before it can be parsed
};

}  // namespace muitare::canbridge
