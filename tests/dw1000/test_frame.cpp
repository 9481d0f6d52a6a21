// IEEE 802.15.4 frame codec and DS-TWR messages: every field checked, every rejection named.
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "bracelet/dw1000/frame.hpp"

namespace bracelet::dw1000 {
namespace {

constexpr std::uint16_t kPan = 0xDECA;
constexpr std::uint16_t kTag = 0x0B01;
constexpr std::uint16_t kAnchor = 0x0A01;

std::vector<std::uint8_t> encode(const Message& m) {
  std::vector<std::uint8_t> b(kMaxMacFrameLength);
  b.resize(encode_message(m, b.data(), b.size()));
  return b;
}

Message report() {
  Message m;
  m.mac = {42, kPan, kTag, kAnchor};
  m.type = MsgType::kReport;
  m.xid = 17;
  m.t_poll_rx = 0xFFFFFFFFFFull;
  m.t_answer_tx = 0x0123456789ull;
  m.t_final_rx = 3;
  return m;
}

TEST(Frame, LayoutIsIeee802154DataWithShortAddresses) {
  const auto b = encode(report());
  ASSERT_EQ(b.size(), kMacHeaderLength + 17);
  const std::vector<std::uint8_t> head = {0x41, 0x88, 42,   0xCA, 0xDE, 0x01,
                                          0x0B, 0x01, 0x0A, 0x6A, 17};
  EXPECT_TRUE(std::equal(head.begin(), head.end(), b.begin()));
  EXPECT_EQ(b[11], 0xFF);
  EXPECT_EQ(b[15], 0xFF);
  EXPECT_EQ(b[16], 0x89);
  EXPECT_EQ(b[20], 0x01);
  EXPECT_EQ(b[21], 3);
}

TEST(Frame, EveryMessageRoundTrips) {
  for (MsgType t : {MsgType::kPoll, MsgType::kAnswer, MsgType::kFinal, MsgType::kReport}) {
    Message m = report();
    m.type = t;
    if (t != MsgType::kReport) m.t_poll_rx = m.t_answer_tx = m.t_final_rx = 0;
    const auto b = encode(m);
    Message out;
    ASSERT_EQ(parse_message(b.data(), b.size(), kPan, kTag, out), Reject::kNone);
    EXPECT_EQ(out.type, t);
    EXPECT_EQ(out.xid, m.xid);
    EXPECT_EQ(out.mac.seq, 42);
    EXPECT_EQ(out.mac.src, kAnchor);
    EXPECT_EQ(out.t_poll_rx, m.t_poll_rx);
    EXPECT_EQ(out.t_answer_tx, m.t_answer_tx);
    EXPECT_EQ(out.t_final_rx, m.t_final_rx);
  }
}

TEST(Frame, EveryRejectionIsNamed) {
  const auto good = encode(report());
  Message out;
  EXPECT_EQ(parse_message(nullptr, 5, kPan, kTag, out), Reject::kTooShort);
  for (std::size_t n = 0; n < kMacHeaderLength + 2; ++n) {
    EXPECT_EQ(parse_message(good.data(), n, kPan, kTag, out), Reject::kTooShort) << n;
  }
  for (std::size_t n = kMacHeaderLength + 2; n < good.size(); ++n) {
    EXPECT_EQ(parse_message(good.data(), n, kPan, kTag, out), Reject::kBadPayload) << n;
  }
  std::vector<std::uint8_t> big(kMaxMacFrameLength + 1, 0);
  std::copy(good.begin(), good.end(), big.begin());
  EXPECT_EQ(parse_message(big.data(), big.size(), kPan, kTag, out), Reject::kTooLong);
  auto b = good;
  b[0] = 0x61;  // security enabled
  EXPECT_EQ(parse_message(b.data(), b.size(), kPan, kTag, out), Reject::kBadFrameControl);
  b = good;
  b[1] = 0xCC;  // long addresses
  EXPECT_EQ(parse_message(b.data(), b.size(), kPan, kTag, out), Reject::kBadFrameControl);
  EXPECT_EQ(parse_message(good.data(), good.size(), 0x1234, kTag, out), Reject::kForeignPan);
  EXPECT_EQ(parse_message(good.data(), good.size(), kPan, 0x0B02, out), Reject::kNotForUs);
  b = good;
  b[5] = b[6] = 0xFF;  // broadcast is for everyone
  EXPECT_EQ(parse_message(b.data(), b.size(), kPan, 0x0B02, out), Reject::kNone);
  b = good;
  b[9] = 0x00;
  EXPECT_EQ(parse_message(b.data(), b.size(), kPan, kTag, out), Reject::kBadPayload);
  EXPECT_STREQ(to_string(Reject::kReplayed), "replayed");
}

TEST(Frame, SequenceFilterRejectsRepeatsPerSource) {
  SeqFilter f;
  EXPECT_TRUE(f.accept(kAnchor, 5));
  EXPECT_FALSE(f.accept(kAnchor, 5));
  EXPECT_TRUE(f.accept(kAnchor + 1, 5));
  EXPECT_TRUE(f.accept(kAnchor, 6));
  EXPECT_TRUE(f.accept(kAnchor, 5));  // not the last one any more
  // More sources than slots: the least recently used is forgotten, the others kept.
  for (std::uint16_t s = 0; s < SeqFilter::kSlots; ++s) EXPECT_TRUE(f.accept(0x100 + s, 1));
  EXPECT_TRUE(f.accept(kAnchor, 5));  // evicted, so accepted again
  EXPECT_FALSE(f.accept(0x100 + SeqFilter::kSlots - 1, 1));
}

TEST(Frame, FcsIsCrc16Kermit) {
  const char* s = "123456789";
  EXPECT_EQ(fcs16(reinterpret_cast<const std::uint8_t*>(s), 9), 0x2189);
  EXPECT_EQ(fcs16(nullptr, 0), 0);
}

}  // namespace
}  // namespace bracelet::dw1000
