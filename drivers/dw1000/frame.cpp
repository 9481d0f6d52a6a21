#include "bracelet/dw1000/frame.hpp"

namespace bracelet::dw1000 {

namespace {

constexpr std::size_t kTsLength = 5;

std::uint16_t get16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (static_cast<unsigned>(p[1]) << 8));
}
void put16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
std::uint64_t get40(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < kTsLength; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}
void put40(std::uint8_t* p, std::uint64_t v) {
  for (std::size_t i = 0; i < kTsLength; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace

const char* to_string(Reject r) {
  switch (r) {
    case Reject::kNone:
      return "none";
    case Reject::kTooShort:
      return "too-short";
    case Reject::kTooLong:
      return "too-long";
    case Reject::kBadFrameControl:
      return "bad-frame-control";
    case Reject::kForeignPan:
      return "foreign-pan";
    case Reject::kNotForUs:
      return "not-for-us";
    case Reject::kBadPayload:
      return "bad-payload";
    case Reject::kReplayed:
      return "replayed";
    case Reject::kUnexpected:
      return "unexpected";
    case Reject::kCount:
      break;
  }
  return "unknown";
}

std::size_t payload_length(MsgType t) {
  switch (t) {
    case MsgType::kPoll:
    case MsgType::kAnswer:
    case MsgType::kFinal:
      return 2;
    case MsgType::kReport:
      return 2 + 3 * kTsLength;
  }
  return 0;
}

std::size_t encode_message(const Message& m, std::uint8_t* out, std::size_t cap) {
  const std::size_t plen = payload_length(m.type);
  const std::size_t n = kMacHeaderLength + plen;
  if (plen == 0 || n > cap || n > kMaxMacFrameLength) return 0;
  put16(out, kFrameControlData);
  out[2] = m.mac.seq;
  put16(out + 3, m.mac.pan_id);
  put16(out + 5, m.mac.dst);
  put16(out + 7, m.mac.src);
  out[9] = static_cast<std::uint8_t>(m.type);
  out[10] = m.xid;
  if (m.type == MsgType::kReport) {
    put40(out + 11, m.t_poll_rx);
    put40(out + 16, m.t_answer_tx);
    put40(out + 21, m.t_final_rx);
  }
  return n;
}

Reject parse_message(const std::uint8_t* data, std::size_t len, std::uint16_t pan_id,
                     std::uint16_t self, Message& out) {
  if (data == nullptr || len < kMacHeaderLength + 2) return Reject::kTooShort;
  if (len > kMaxMacFrameLength) return Reject::kTooLong;
  if (get16(data) != kFrameControlData) return Reject::kBadFrameControl;
  MacHeader h;
  h.seq = data[2];
  h.pan_id = get16(data + 3);
  h.dst = get16(data + 5);
  h.src = get16(data + 7);
  if (h.pan_id != pan_id) return Reject::kForeignPan;
  if (h.dst != self && h.dst != kBroadcastAddress) return Reject::kNotForUs;
  const std::uint8_t code = data[9];
  MsgType t;
  switch (code) {
    case static_cast<std::uint8_t>(MsgType::kPoll):
      t = MsgType::kPoll;
      break;
    case static_cast<std::uint8_t>(MsgType::kAnswer):
      t = MsgType::kAnswer;
      break;
    case static_cast<std::uint8_t>(MsgType::kFinal):
      t = MsgType::kFinal;
      break;
    case static_cast<std::uint8_t>(MsgType::kReport):
      t = MsgType::kReport;
      break;
    default:
      return Reject::kBadPayload;
  }
  if (len != kMacHeaderLength + payload_length(t)) return Reject::kBadPayload;
  out = Message{};
  out.mac = h;
  out.type = t;
  out.xid = data[10];
  if (t == MsgType::kReport) {
    out.t_poll_rx = get40(data + 11);
    out.t_answer_tx = get40(data + 16);
    out.t_final_rx = get40(data + 21);
  }
  return Reject::kNone;
}

bool SeqFilter::accept(std::uint16_t src, std::uint8_t seq) {
  ++clock_;
  for (std::size_t i = 0; i < used_; ++i) {
    if (slots_[i].src == src) {
      if (slots_[i].seq == seq) return false;
      slots_[i].seq = seq;
      slots_[i].stamp = clock_;
      return true;
    }
  }
  std::size_t k = used_;
  if (used_ < kSlots) {
    ++used_;
  } else {
    k = 0;
    for (std::size_t i = 1; i < kSlots; ++i) {
      if (slots_[i].stamp < slots_[k].stamp) k = i;
    }
  }
  slots_[k] = Slot{src, seq, clock_};
  return true;
}

std::uint16_t fcs16(const std::uint8_t* data, std::size_t len) {
  std::uint16_t crc = 0;
  for (std::size_t i = 0; i < len; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ data[i]);
    for (int b = 0; b < 8; ++b) {
      crc = (crc & 1u) ? static_cast<std::uint16_t>((crc >> 1) ^ 0x8408u)
                       : static_cast<std::uint16_t>(crc >> 1);
    }
  }
  return crc;
}

}  // namespace bracelet::dw1000
