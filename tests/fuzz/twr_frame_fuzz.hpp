// One fuzz input through the DS-TWR frame parser, as a receiving tag or anchor would see it. Shared
// by the libFuzzer target (fuzz_twr_frame.cpp, clang only) and the GoogleTest that replays the
// committed corpus (test_fuzz_corpus.cpp), so the regular suite runs the same code.
//
// Input: octet 0 selects the receiver (bit 0: tag 0x0B01 or anchor 0x0A01; bit 1: a second frame
// follows at the offset in octet 1), the rest is the received frame (without FCS). Checked
// properties, a violation traps: an accepted frame re-encodes to the same octets; the duplicate
// filter rejects an immediate repeat; nothing reads outside the input (ASan/UBSan builds).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "bracelet/dw1000/frame.hpp"

namespace bracelet::fuzz {

inline dw1000::Reject fuzz_twr_frame_one(const std::uint8_t* data, std::size_t size,
                                         std::uint16_t self, dw1000::SeqFilter& filter) {
  dw1000::Message m;
  const dw1000::Reject r = dw1000::parse_message(data, size, 0xDECA, self, m);
  if (r != dw1000::Reject::kNone) return r;
  std::uint8_t out[dw1000::kMaxMacFrameLength];
  const std::size_t n = dw1000::encode_message(m, out, sizeof out);
  if (n != size || std::memcmp(out, data, n) != 0) __builtin_trap();
  if (filter.accept(m.mac.src, m.mac.seq) && filter.accept(m.mac.src, m.mac.seq)) __builtin_trap();
  return r;
}

/// Returns the first frame's verdict.
inline dw1000::Reject fuzz_twr_frame(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return dw1000::Reject::kTooShort;
  const std::uint16_t self = (data[0] & 1) ? 0x0A01 : 0x0B01;
  dw1000::SeqFilter filter;
  const std::uint8_t* frame = data + 1;
  std::size_t len = size - 1;
  std::size_t second = len;
  if ((data[0] & 2) && len >= 1) {
    second = frame[0];
    ++frame;
    --len;
    if (second > len) second = len;
  }
  const dw1000::Reject r = fuzz_twr_frame_one(frame, second, self, filter);
  if (second < len) (void)fuzz_twr_frame_one(frame + second, len - second, self, filter);
  return r;
}

}  // namespace bracelet::fuzz
