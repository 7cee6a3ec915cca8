// Status codes and a small Result<T> for code built without exceptions (shared/, firmware/).
// Every failure that can happen at run time is a returned Status; programming errors use MUITARE_ASSERT.
#pragma once

#include <cstdint>
#include <utility>

namespace muitare {

enum class Status : uint8_t {
  kOk = 0,
  kNoSpace,        // a fixed-capacity container or queue is full
  kEmpty,          // nothing to read
  kInvalidArgument,
  kMalformed,      // input bytes do not decode
  kBadVersion,     // a message version this build does not understand
  kBadCrc,
  kOutOfRange,
  kTimeout,
  kBusy,           // the resource is in use (e.g. an ISO-TP transfer already running)
  kIoError,        // the OS or the bus reported an error
  kNotFound,
  kUnsupported,
  kStale,          // input older than what was already accepted (sequence numbers)
};

constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kNoSpace: return "no space";
    case Status::kEmpty: return "empty";
    case Status::kInvalidArgument: return "invalid argument";
    case Status::kMalformed: return "malformed";
    case Status::kBadVersion: return "bad version";
    case Status::kBadCrc: return "bad crc";
    case Status::kOutOfRange: return "out of range";
    case Status::kTimeout: return "timeout";
    case Status::kBusy: return "busy";
    case Status::kIoError: return "io error";
    case Status::kNotFound: return "not found";
    case Status::kUnsupported: return "unsupported";
    case Status::kStale: return "stale";
  }
  return "unknown";
}

// A value or a failure status. T must be default-constructible (fixed-memory code favours plain structs).
template <typename T>
class Result {
 public:
  constexpr Result(T value) : value_(std::move(value)), status_(Status::kOk) {}  // NOLINT: implicit by design
  constexpr Result(Status failure) : value_(), status_(failure) {}               // NOLINT: implicit by design

  constexpr bool ok() const { return status_ == Status::kOk; }
  constexpr explicit operator bool() const { return ok(); }
  constexpr Status status() const { return status_; }
  constexpr const T& value() const { return value_; }
  constexpr T& value() { return value_; }
  constexpr const T& operator*() const { return value_; }
  constexpr T& operator*() { return value_; }
  constexpr const T* operator->() const { return &value_; }
  constexpr T* operator->() { return &value_; }

 private:
  T value_;
  Status status_;
};

}  // namespace muitare
