#include "bracelet/app/node_record.hpp"

#include <cstring>

namespace bracelet::app {

namespace {

struct Writer {
  std::uint8_t* p;
  void u8(std::uint8_t v) { *p++ = v; }
  void u16(std::uint16_t v) {
    u8(static_cast<std::uint8_t>(v));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) {
    u16(static_cast<std::uint16_t>(v));
    u16(static_cast<std::uint16_t>(v >> 16));
  }
  void u64(std::uint64_t v) {
    u32(static_cast<std::uint32_t>(v));
    u32(static_cast<std::uint32_t>(v >> 32));
  }
  void f32(float f) {
    std::uint32_t v = 0;
    std::memcpy(&v, &f, 4);
    u32(v);
  }
};

struct Reader {
  const std::uint8_t* p;
  std::uint8_t u8() { return *p++; }
  std::uint16_t u16() {
    const std::uint16_t lo = u8();
    return static_cast<std::uint16_t>(lo | (u8() << 8));
  }
  std::uint32_t u32() {
    const std::uint32_t lo = u16();
    return lo | (static_cast<std::uint32_t>(u16()) << 16);
  }
  std::uint64_t u64() {
    const std::uint64_t lo = u32();
    return lo | (static_cast<std::uint64_t>(u32()) << 32);
  }
  float f32() {
    const std::uint32_t v = u32();
    float f = 0;
    std::memcpy(&f, &v, 4);
    return f;
  }
};

}  // namespace

const char* to_string(RecordError e) {
  switch (e) {
    case RecordError::kOk:
      return "ok";
    case RecordError::kShort:
      return "shorter than a record";
    case RecordError::kMagic:
      return "no record magic";
    case RecordError::kVersion:
      return "unknown record version";
    case RecordError::kLength:
      return "wrong payload length";
    case RecordError::kCrc:
      return "CRC mismatch";
  }
  return "?";
}

namespace {

// CRC-16/CCITT-FALSE one byte at a time: entry b is the CRC register's change for a top byte b.
// 512 bytes of flash instead of a bit loop, since every tick's record is checksummed.
struct Crc16Table {
  std::uint16_t v[256];
  constexpr Crc16Table() : v() {
    for (int b = 0; b < 256; ++b) {
      std::uint16_t crc = static_cast<std::uint16_t>(b << 8);
      for (int i = 0; i < 8; ++i)
        crc = static_cast<std::uint16_t>((crc & 0x8000) ? (crc << 1) ^ 0x1021 : (crc << 1));
      v[b] = crc;
    }
  }
};
constexpr Crc16Table kCrc16Table;

}  // namespace

std::uint16_t crc16_ccitt(const std::uint8_t* data, std::size_t len) {
  std::uint16_t crc = 0xffff;
  for (std::size_t i = 0; i < len; ++i)
    crc = static_cast<std::uint16_t>((crc << 8) ^ kCrc16Table.v[((crc >> 8) ^ data[i]) & 0xFF]);
  return crc;
}

void encode_node_record(const NodeRecord& r, std::uint8_t (&out)[kNodeRecordBytes]) {
  Writer w{out};
  w.u8(0x42);
  w.u8(0x4e);
  w.u8(kNodeRecordVersion);
  w.u8(static_cast<std::uint8_t>(kNodeRecordPayload));
  w.u32(r.tick);
  w.u64(r.t_us);
  w.u8(r.method);
  w.u8(r.units);
  w.u16(r.flags);
  for (const UnitRecord& u : r.unit) {
    for (float v : u.q_nav_body) w.f32(v);
    for (float v : u.p_nav_m) w.f32(v);
    for (float v : u.p_var_m2) w.f32(v);
    w.u16(u.flags);
  }
  w.u16(crc16_ccitt(out, kNodeRecordBytes - 2));
}

RecordError decode_node_record(const std::uint8_t* data, std::size_t len, NodeRecord& r) {
  if (len < 4) return RecordError::kShort;
  if (data[0] != 0x42 || data[1] != 0x4e) return RecordError::kMagic;
  if (data[2] != kNodeRecordVersion) return RecordError::kVersion;
  if (data[3] != kNodeRecordPayload) return RecordError::kLength;
  if (len < kNodeRecordBytes) return RecordError::kShort;
  const std::uint16_t crc =
      static_cast<std::uint16_t>(data[kNodeRecordBytes - 2] | (data[kNodeRecordBytes - 1] << 8));
  if (crc != crc16_ccitt(data, kNodeRecordBytes - 2)) return RecordError::kCrc;
  Reader rd{data + 4};
  r.tick = rd.u32();
  r.t_us = rd.u64();
  r.method = rd.u8();
  r.units = rd.u8();
  r.flags = rd.u16();
  for (UnitRecord& u : r.unit) {
    for (float& v : u.q_nav_body) v = rd.f32();
    for (float& v : u.p_nav_m) v = rd.f32();
    for (float& v : u.p_var_m2) v = rd.f32();
    u.flags = rd.u16();
  }
  return RecordError::kOk;
}

}  // namespace bracelet::app
