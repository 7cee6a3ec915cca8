// A fixed-buffer text line builder (no printf: newlib-nano's pulls in malloc and soft double).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace muitare::firmware::golden {

class LineWriter {
 public:
  LineWriter& str(const char* s) {
    while (*s != '\0' && n_ + 1 < sizeof buf_) buf_[n_++] = *s++;
    buf_[n_] = '\0';
    return *this;
  }
  LineWriter& dec(uint64_t v) {
    char tmp[21];
    int i = 0;
    do {
      tmp[i++] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v != 0);
    while (i > 0 && n_ + 1 < sizeof buf_) buf_[n_++] = tmp[--i];
    buf_[n_] = '\0';
    return *this;
  }
  LineWriter& hex(uint32_t v) {
    static const char kDigits[] = "0123456789abcdef";
    for (int s = 28; s >= 0 && n_ + 1 < sizeof buf_; s -= 4) buf_[n_++] = kDigits[(v >> s) & 0xF];
    buf_[n_] = '\0';
    return *this;
  }
  LineWriter& bits(float f) {
    uint32_t b;
    std::memcpy(&b, &f, 4);
    return hex(b);
  }
  const char* c_str() const { return buf_; }
  size_t size() const { return n_; }
  void clear() {
    n_ = 0;
    buf_[0] = '\0';
  }

 private:
  char buf_[160] = {};
  size_t n_ = 0;
};

// FNV-1a, 32 bit: a digest of outputs that is the same on every target.
class Fnv1a {
 public:
  void add(const void* data, size_t n) {
    const auto* p = static_cast<const uint8_t*>(data);
    for (size_t i = 0; i < n; ++i) h_ = (h_ ^ p[i]) * 16777619u;
  }
  void add_u32(uint32_t v) { add(&v, 4); }
  void add_f32(float f) { add(&f, 4); }
  uint32_t value() const { return h_; }

 private:
  uint32_t h_ = 2166136261u;
};

}  // namespace muitare::firmware::golden
