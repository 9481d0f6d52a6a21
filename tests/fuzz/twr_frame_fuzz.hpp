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

#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/frame.hpp"
#include "bracelet/dw1000/twr.hpp"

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

/// A bus where DEV_ID reads 0xDECA0130 and everything else reads zero; writes succeed.
struct FakeBus : hal::Spi, hal::Gpio, hal::Clock {
  std::uint64_t t_us = 0;
  hal::Status transfer(std::uint8_t, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                       std::uint32_t) override {
    if (rx) {
      std::memset(rx, 0, len);
      if (tx && tx[0] == 0x00 && len == 5) {
        rx[1] = 0x30;
        rx[2] = 0x01;
        rx[3] = 0xCA;
        rx[4] = 0xDE;
      }
    }
    return hal::Status::kOk;
  }
  hal::Status set(std::uint32_t, bool) override { return hal::Status::kOk; }
  hal::Status get(std::uint32_t, bool& level) override {
    level = false;
    return hal::Status::kOk;
  }
  hal::Status wait_edge(std::uint32_t, hal::Edge, std::uint32_t, std::uint64_t&) override {
    return hal::Status::kTimeout;
  }
  std::uint64_t now_us() override { return t_us; }
  void sleep_us(std::uint32_t us) override { t_us += us; }
};

/// Feeds the frames to a tag waiting for its first Answer and to an anchor; every frame must be
/// either rejected (counted) or change the role's state.
inline void fuzz_roles(const std::uint8_t* frame, std::size_t first, std::size_t len) {
  FakeBus bus_t, bus_a;
  dw1000::Config ct;
  ct.short_address = 0x0B01;
  dw1000::Dw1000 dt(bus_t, bus_t, bus_t, ct);
  dw1000::Config ca;
  ca.short_address = 0x0A01;
  dw1000::Dw1000 da(bus_a, bus_a, bus_a, ca);
  if (dt.init() != dw1000::Error::kOk || da.init() != dw1000::Error::kOk) __builtin_trap();
  dw1000::TwrTag tag(dt, bus_t);
  dw1000::TwrAnchor anchor(da, bus_a);
  if (!tag.start_round() || anchor.start() != dw1000::Error::kOk) __builtin_trap();
  const std::size_t parts[2][2] = {{0, first}, {first, len - first}};
  for (const auto& p : parts) {
    if (p[1] == 0 && p[0] != 0) continue;
    const std::uint32_t tag_before = tag.counters().rejected_total() + tag.counters().gaps;
    tag.on_frame(frame + p[0], p[1], 0x123456789Aull);
    const std::uint32_t anchor_before = anchor.counters().rejected_total() +
                                        anchor.counters().exchanges + anchor.counters().ranges_ok;
    anchor.on_frame(frame + p[0], p[1], 0x0000000100ull);
    if (tag.counters().rejected_total() + tag.counters().gaps == tag_before) __builtin_trap();
    if (anchor.counters().rejected_total() + anchor.counters().exchanges +
            anchor.counters().ranges_ok + anchor.counters().tx_late ==
        anchor_before) {
      __builtin_trap();
    }
  }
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
  fuzz_roles(frame, second, len);
  return r;
}

}  // namespace bracelet::fuzz
