#include "bracelet/hal/mcu/text.hpp"

namespace bracelet::hal::mcu {

TextBuf& TextBuf::put(char c) {
  if (len_ + 1 < cap_) {
    buf_[len_++] = c;
    buf_[len_] = '\0';
  } else {
    truncated_ = true;
  }
  return *this;
}

TextBuf& TextBuf::put(const char* s) {
  while (*s) put(*s++);
  return *this;
}

TextBuf& TextBuf::dec(std::uint64_t v) {
  char d[20];
  int n = 0;
  do {
    d[n++] = static_cast<char>('0' + v % 10u);
    v /= 10u;
  } while (v);
  while (n) put(d[--n]);
  return *this;
}

TextBuf& TextBuf::sdec(std::int64_t v) {
  if (v < 0) {
    put('-');
    return dec(static_cast<std::uint64_t>(-(v + 1)) + 1u);
  }
  return dec(static_cast<std::uint64_t>(v));
}

TextBuf& TextBuf::hex8(std::uint8_t v) {
  static const char kDigits[] = "0123456789abcdef";
  put(kDigits[v >> 4]);
  return put(kDigits[v & 0xF]);
}

TextBuf& TextBuf::hex(std::uint32_t v) {
  static const char kDigits[] = "0123456789abcdef";
  put("0x");
  int shift = 28;
  while (shift > 0 && ((v >> shift) & 0xF) == 0) shift -= 4;
  for (; shift >= 0; shift -= 4) put(kDigits[(v >> shift) & 0xF]);
  return *this;
}

TextBuf& TextBuf::scaled(std::int64_t value, int decimals) {
  std::uint64_t p = 1;
  for (int i = 0; i < decimals; ++i) p *= 10u;
  const bool neg = value < 0;
  const std::uint64_t a =
      neg ? static_cast<std::uint64_t>(-(value + 1)) + 1u : static_cast<std::uint64_t>(value);
  if (neg) put('-');
  dec(a / p);
  if (decimals > 0) {
    put('.');
    std::uint64_t frac = a % p;
    for (std::uint64_t q = p / 10u; q > 0; q /= 10u) {
      put(static_cast<char>('0' + frac / q));
      frac %= q;
    }
  }
  return *this;
}

TextBuf& TextBuf::fixed(double v, int decimals) {
  double p = 1.0;
  for (int i = 0; i < decimals; ++i) p *= 10.0;
  const double s = v * p;
  if (!(s > -9.0e18 && s < 9.0e18)) return put("nan");  // out of range or not a number
  const double r = s < 0 ? s - 0.5 : s + 0.5;
  auto iv = static_cast<std::int64_t>(r);  // truncation toward zero of s +- 0.5: round half away
  if (iv == 0 && v < 0) put('-');          // printf keeps the sign of a small negative: "-0.000"
  return scaled(iv, decimals);
}

}  // namespace bracelet::hal::mcu
