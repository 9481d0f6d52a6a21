// The output record codec (node_record.hpp) and the method names of the node loop.
#include <gtest/gtest.h>

#include <cstring>

#include "bracelet/app/arm_node.hpp"
#include "bracelet/app/node_record.hpp"

namespace app = bracelet::app;

namespace {

app::NodeRecord sample_record() {
  app::NodeRecord r;
  r.tick = 123456;
  r.t_us = 0x0123456789abULL;
  r.method = static_cast<std::uint8_t>(app::ArmMethod::kBest);
  r.units = 2;
  r.flags = app::kNodeRoundOverBudget;
  for (int u = 0; u < 2; ++u) {
    for (int i = 0; i < 4; ++i) r.unit[u].q_nav_body[i] = 0.1f * static_cast<float>(i + u);
    for (int i = 0; i < 3; ++i) {
      r.unit[u].p_nav_m[i] = 1.5f + static_cast<float>(i) - static_cast<float>(u);
      r.unit[u].p_var_m2[i] = 1e-4f * static_cast<float>(i + 1);
    }
    r.unit[u].flags = static_cast<std::uint16_t>(app::kUnitUwbRound | (u ? app::kUnitUwbGap : 0));
  }
  return r;
}

}  // namespace

TEST(NodeRecord, RoundTripsEveryField) {
  const app::NodeRecord r = sample_record();
  std::uint8_t b[app::kNodeRecordBytes];
  app::encode_node_record(r, b);
  EXPECT_EQ(b[0], 0x42);
  EXPECT_EQ(b[1], 0x4e);
  EXPECT_EQ(b[3], app::kNodeRecordPayload);
  app::NodeRecord d;
  ASSERT_EQ(app::decode_node_record(b, sizeof b, d), app::RecordError::kOk);
  EXPECT_EQ(d.tick, r.tick);
  EXPECT_EQ(d.t_us, r.t_us);
  EXPECT_EQ(d.method, r.method);
  EXPECT_EQ(d.units, r.units);
  EXPECT_EQ(d.flags, r.flags);
  for (int u = 0; u < 2; ++u) {
    EXPECT_EQ(std::memcmp(&d.unit[u].q_nav_body, &r.unit[u].q_nav_body, 16), 0);
    EXPECT_EQ(std::memcmp(&d.unit[u].p_nav_m, &r.unit[u].p_nav_m, 12), 0);
    EXPECT_EQ(std::memcmp(&d.unit[u].p_var_m2, &r.unit[u].p_var_m2, 12), 0);
    EXPECT_EQ(d.unit[u].flags, r.unit[u].flags);
  }
}

TEST(NodeRecord, CrcIsCcittFalse) {
  // The standard check value of CRC-16/CCITT-FALSE.
  const char* s = "123456789";
  EXPECT_EQ(app::crc16_ccitt(reinterpret_cast<const std::uint8_t*>(s), 9), 0x29b1);
}

TEST(NodeRecord, RejectsEveryCorruption) {
  std::uint8_t b[app::kNodeRecordBytes];
  app::encode_node_record(sample_record(), b);
  app::NodeRecord d;
  EXPECT_EQ(app::decode_node_record(b, 3, d), app::RecordError::kShort);
  EXPECT_EQ(app::decode_node_record(b, sizeof b - 1, d), app::RecordError::kShort);
  // Every single-bit flip anywhere is caught (magic, version, length or CRC).
  for (std::size_t i = 0; i < sizeof b; ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      std::uint8_t c[app::kNodeRecordBytes];
      std::memcpy(c, b, sizeof b);
      c[i] = static_cast<std::uint8_t>(c[i] ^ (1u << bit));
      EXPECT_NE(app::decode_node_record(c, sizeof c, d), app::RecordError::kOk)
          << "byte " << i << " bit " << bit;
    }
  }
  std::uint8_t c[app::kNodeRecordBytes];
  std::memcpy(c, b, sizeof b);
  c[0] = 0;
  EXPECT_EQ(app::decode_node_record(c, sizeof c, d), app::RecordError::kMagic);
  std::memcpy(c, b, sizeof b);
  c[2] = 2;
  EXPECT_EQ(app::decode_node_record(c, sizeof c, d), app::RecordError::kVersion);
  std::memcpy(c, b, sizeof b);
  c[3] = 99;
  EXPECT_EQ(app::decode_node_record(c, sizeof c, d), app::RecordError::kLength);
  std::memcpy(c, b, sizeof b);
  c[20] ^= 0xff;
  EXPECT_EQ(app::decode_node_record(c, sizeof c, d), app::RecordError::kCrc);
}

TEST(ArmMethodNames, ParseWhatToStringPrints) {
  for (int i = 0; i < app::kArmMethodCount; ++i) {
    const auto m = static_cast<app::ArmMethod>(i);
    app::ArmMethod p = app::ArmMethod::kImuEuler;
    ASSERT_TRUE(app::parse_arm_method(app::to_string(m), p)) << app::to_string(m);
    EXPECT_EQ(p, m);
  }
  app::ArmMethod p = app::ArmMethod::kUwb;
  EXPECT_FALSE(app::parse_arm_method("imu-uwb", p));
  EXPECT_FALSE(app::parse_arm_method(nullptr, p));
  EXPECT_EQ(p, app::ArmMethod::kUwb);
}
