// IEEE 802.15.4 data frames for DS-TWR, and the four ranging messages carried in them.
//
// Frame (octets, little endian; the 2-octet FCS is appended and checked by the DW1000 and is not
// part of the buffers here):
//   0-1  frame control 0x8841: data frame, no security, PAN id compression, short dst and src, v0
//   2    sequence number
//   3-4  destination PAN id
//   5-6  destination short address (0xFFFF broadcast)
//   7-8  source short address
//   9..  payload: function code, exchange id, message fields
//
// Messages (payload):
//   Poll   0x61 xid                              tag -> anchor
//   Answer 0x50 xid                              anchor -> tag
//   Final  0x69 xid                              tag -> anchor
//   Report 0x6A xid t_poll_rx(5) t_answer_tx(5) t_final_rx(5)   anchor -> tag, anchor's 40-bit
//   stamps
// xid is the Poll's sequence number, echoed by every message of that exchange.
//
// Everything received is untrusted: parse_frame() and parse_message() check every length and field
// before reading it and say why a frame was rejected. No heap, no exceptions, no I/O.
#pragma once

#include <cstddef>
#include <cstdint>

namespace bracelet::dw1000 {

constexpr std::uint16_t kFrameControlData = 0x8841;
constexpr std::uint16_t kBroadcastAddress = 0xFFFF;
constexpr std::size_t kMacHeaderLength = 9;
/// Largest frame without FCS (127-octet PSDU minus the FCS).
constexpr std::size_t kMaxMacFrameLength = 125;

enum class MsgType : std::uint8_t { kPoll = 0x61, kAnswer = 0x50, kFinal = 0x69, kReport = 0x6A };

/// Why a received frame was not used. Counted per reason by whoever parses.
enum class Reject : std::uint8_t {
  kNone = 0,
  kTooShort,         ///< shorter than the MAC header + function code + xid
  kTooLong,          ///< longer than 125 octets
  kBadFrameControl,  ///< not a data frame with short addresses, PAN id compression, no security
  kForeignPan,       ///< other PAN id
  kNotForUs,         ///< destination neither our address nor broadcast
  kBadPayload,       ///< unknown function code or wrong length for the message type
  kReplayed,         ///< sequence number already seen from this source, or a stale exchange id
  kUnexpected,       ///< well formed, but not the message or the source the state machine awaits
  kCount
};
constexpr std::size_t kRejectCount = static_cast<std::size_t>(Reject::kCount);
const char* to_string(Reject r);

struct MacHeader {
  std::uint8_t seq = 0;
  std::uint16_t pan_id = 0;
  std::uint16_t dst = 0;
  std::uint16_t src = 0;
};

struct Message {
  MacHeader mac;
  MsgType type = MsgType::kPoll;
  std::uint8_t xid = 0;
  // Report only: the anchor's timestamps of this exchange (40 bit).
  std::uint64_t t_poll_rx = 0;
  std::uint64_t t_answer_tx = 0;
  std::uint64_t t_final_rx = 0;
};

/// Length of the payload (function code included) of each message type.
std::size_t payload_length(MsgType t);

/// Encodes `m` into `out` (room `cap`); returns the frame length, 0 if it does not fit.
std::size_t encode_message(const Message& m, std::uint8_t* out, std::size_t cap);

/// Parses a frame received by a node on `pan_id` with address `self`: checks length, frame control,
/// PAN and destination, then the payload. On kNone, `out` holds the message.
Reject parse_message(const std::uint8_t* data, std::size_t len, std::uint16_t pan_id,
                     std::uint16_t self, Message& out);

/// Per-source duplicate filter: remembers the last sequence number from up to kSlots sources (least
/// recently used slot replaced). accept() is false for a repeat of the last number from that
/// source.
class SeqFilter {
 public:
  static constexpr std::size_t kSlots = 8;
  bool accept(std::uint16_t src, std::uint8_t seq);
  void clear() { used_ = 0; }

 private:
  struct Slot {
    std::uint16_t src;
    std::uint8_t seq;
    std::uint32_t stamp;
  };
  Slot slots_[kSlots] = {};
  std::size_t used_ = 0;
  std::uint32_t clock_ = 0;
};

/// CRC-16 of IEEE 802.15.4 (ITU-T, polynomial x^16 + x^12 + x^5 + 1, reflected, initial 0): the FCS
/// the DW1000 appends. Used by host-sim's chip model.
std::uint16_t fcs16(const std::uint8_t* data, std::size_t len);

}  // namespace bracelet::dw1000
