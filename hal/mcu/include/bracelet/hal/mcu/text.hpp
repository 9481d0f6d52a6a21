// A fixed-capacity text buffer for messages and output records on the MCU: no heap, no printf
// (newlib's float formatting allocates). Text beyond the capacity is cut and `truncated()` says so.
#pragma once

#include <cstddef>
#include <cstdint>

namespace bracelet::hal::mcu {

class TextBuf {
 public:
  TextBuf(char* storage, std::size_t capacity) : buf_(storage), cap_(capacity) { clear(); }

  void clear() {
    len_ = 0;
    truncated_ = false;
    if (cap_) buf_[0] = '\0';
  }
  TextBuf& put(char c);
  TextBuf& put(const char* s);
  /// Unsigned decimal.
  TextBuf& dec(std::uint64_t v);
  /// Signed decimal.
  TextBuf& sdec(std::int64_t v);
  /// Two lower-case hex digits.
  TextBuf& hex8(std::uint8_t v);
  /// "0x" and lower-case hex digits, no leading zeros.
  TextBuf& hex(std::uint32_t v);
  /// `v` with `decimals` digits after the point, rounded to nearest (exact ties away from zero,
  /// where printf rounds them to even), for |v| < 9e18 / 10^decimals (else "nan"). decimals <= 9.
  TextBuf& fixed(double v, int decimals);
  /// `value / 10^decimals` exactly, from an integer (times, counts).
  TextBuf& scaled(std::int64_t value, int decimals);

  const char* c_str() const { return buf_; }
  std::size_t size() const { return len_; }
  bool truncated() const { return truncated_; }

 private:
  char* buf_;
  std::size_t cap_;
  std::size_t len_ = 0;
  bool truncated_ = false;
};

/// A TextBuf with its own storage.
template <std::size_t N>
class Text : public TextBuf {
 public:
  Text() : TextBuf(storage_, N) {}
  Text(const Text&) = delete;
  Text& operator=(const Text&) = delete;

 private:
  char storage_[N];
};

}  // namespace bracelet::hal::mcu
