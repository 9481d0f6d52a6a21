#include "bracelet/dw1000/twr.hpp"

namespace bracelet::dw1000 {

bool ds_twr_tof_ticks(const TwrTimestamps& ts, double& tof_ticks) {
  const std::uint64_t round1 = ts_diff(ts.t_answer_rx, ts.t_poll_tx);
  const std::uint64_t reply1 = ts_diff(ts.t_answer_tx, ts.t_poll_rx);
  const std::uint64_t round2 = ts_diff(ts.t_final_rx, ts.t_answer_tx);
  const std::uint64_t reply2 = ts_diff(ts.t_final_tx, ts.t_answer_rx);
  if (round1 >= kMaxTwrIntervalTicks || reply1 >= kMaxTwrIntervalTicks ||
      round2 >= kMaxTwrIntervalTicks || reply2 >= kMaxTwrIntervalTicks) {
    return false;
  }
  const auto r1 = static_cast<std::int64_t>(round1);
  const auto d1 = static_cast<std::int64_t>(reply1);
  const auto r2 = static_cast<std::int64_t>(round2);
  const auto d2 = static_cast<std::int64_t>(reply2);
  const std::int64_t den = r1 + r2 + d1 + d2;
  if (den == 0) return false;
  // tof = (Tround1 Tround2 - Treply1 Treply2) / (Tround1 + Tround2 + Treply1 + Treply2)
  const std::int64_t num = r1 * r2 - d1 * d2;  // exact: each factor < 2^31
  tof_ticks = static_cast<double>(num) / static_cast<double>(den);
  return true;
}

double ss_twr_tof_ticks(const TwrTimestamps& ts) {
  const double round1 = static_cast<double>(ts_diff(ts.t_answer_rx, ts.t_poll_tx));
  const double reply1 = static_cast<double>(ts_diff(ts.t_answer_tx, ts.t_poll_rx));
  return 0.5 * (round1 - reply1);
}

const char* to_string(RangeStatus s) {
  switch (s) {
    case RangeStatus::kOk:
      return "ok";
    case RangeStatus::kNotAttempted:
      return "not-attempted";
    case RangeStatus::kNoAnswer:
      return "no-answer";
    case RangeStatus::kNoReport:
      return "no-report";
    case RangeStatus::kTxLate:
      return "tx-late";
    case RangeStatus::kBadTimestamps:
      return "bad-timestamps";
    case RangeStatus::kWatchdog:
      return "watchdog";
    case RangeStatus::kDriverError:
      return "driver-error";
    case RangeStatus::kImplausible:
      return "implausible";
  }
  return "unknown";
}

// ---- Tag
// ------------------------------------------------------------------------------------------------

TwrTag::TwrTag(Dw1000& radio, hal::Clock& clock, const TagParams& params)
    : radio_(radio), clock_(clock), params_(params) {
  if (params_.n_anchors > kMaxAnchors) params_.n_anchors = kMaxAnchors;
}

bool TwrTag::start_round() {
  if (state_ != State::kIdle) return false;
  round_ = RangingRound{};
  round_.index = round_index_++;
  round_.t_start_us = clock_.now_us();
  round_.n_anchors = params_.n_anchors;
  for (std::size_t i = 0; i < params_.n_anchors; ++i) round_.anchors[i].anchor = params_.anchors[i];
  ready_ = false;
  ++counters_.rounds;
  current_ = 0;
  if (params_.n_anchors == 0) {
    ready_ = true;
    return true;
  }
  begin_exchange();
  return true;
}

bool TwrTag::take_round(RangingRound& out) {
  if (!ready_) return false;
  out = round_;
  ready_ = false;
  return true;
}

void TwrTag::begin_exchange() {
  ++counters_.exchanges;
  ts_ = TwrTimestamps{};
  have_poll_tx_ = false;
  final_pending_ = false;
  xid_ = seq_;
  Message m;
  m.mac.seq = seq_++;
  m.mac.pan_id = radio_.config().pan_id;
  m.mac.dst = params_.anchors[current_];
  m.mac.src = radio_.config().short_address;
  m.type = MsgType::kPoll;
  m.xid = xid_;
  std::uint8_t buf[kMaxMacFrameLength];
  const std::size_t n = encode_message(m, buf, sizeof buf);
  const std::uint64_t now = clock_.now_us();
  round_.anchors[current_].t_poll_tx_us = now;
  deadline_us_ = now + params_.exchange_timeout_us;
  state_ = State::kWaitAnswer;
  if (radio_.set_rx_timeout_us(params_.answer_timeout_us) != Error::kOk ||
      radio_.load_tx_frame(buf, n) != Error::kOk || radio_.start_tx(true) != Error::kOk) {
    ++counters_.driver_errors;
    end_exchange(RangeStatus::kDriverError);
  }
}

void TwrTag::end_exchange(RangeStatus status) {
  AnchorRange& a = round_.anchors[current_];
  a.status = status;
  if (status == RangeStatus::kOk) {
    ++counters_.ranges_ok;
  } else {
    a.valid = false;
    ++counters_.gaps;
    (void)radio_.idle();
  }
  ++current_;
  if (current_ < params_.n_anchors) {
    begin_exchange();
  } else {
    state_ = State::kIdle;
    ready_ = true;
  }
}

void TwrTag::reject(Reject r) {
  ++counters_.rejected[static_cast<std::size_t>(r)];
}

void TwrTag::rearm_rx() {
  if (radio_.start_rx() != Error::kOk) {
    ++counters_.driver_errors;
    end_exchange(RangeStatus::kDriverError);
  }
}

void TwrTag::on_frame(const std::uint8_t* data, std::size_t len, std::uint64_t rx_stamp) {
  Message m;
  const Reject r =
      parse_message(data, len, radio_.config().pan_id, radio_.config().short_address, m);
  if (r != Reject::kNone) {
    reject(r);
    if (state_ != State::kIdle) rearm_rx();
    return;
  }
  const bool from_current = state_ != State::kIdle && m.mac.src == params_.anchors[current_];
  const MsgType want = state_ == State::kWaitAnswer ? MsgType::kAnswer : MsgType::kReport;
  if (!from_current || m.type != want) {
    reject(Reject::kUnexpected);
    if (state_ != State::kIdle) rearm_rx();
    return;
  }
  if (m.xid != xid_ || !seq_filter_.accept(m.mac.src, m.mac.seq)) {
    reject(Reject::kReplayed);
    rearm_rx();
    return;
  }
  if (state_ == State::kWaitAnswer) {
    if (!have_poll_tx_) {  // the Poll's TX event must come first; without t1 the exchange is void
      end_exchange(RangeStatus::kBadTimestamps);
      return;
    }
    ts_.t_answer_rx = rx_stamp;
    Message f;
    f.mac.seq = seq_++;
    f.mac.pan_id = radio_.config().pan_id;
    f.mac.dst = params_.anchors[current_];
    f.mac.src = radio_.config().short_address;
    f.type = MsgType::kFinal;
    f.xid = xid_;
    std::uint8_t buf[kMaxMacFrameLength];
    const std::size_t n = encode_message(f, buf, sizeof buf);
    const std::uint64_t dx = ts_add(rx_stamp, us_to_ticks(params_.final_reply_delay_us));
    if (radio_.set_rx_timeout_us(params_.report_timeout_us) != Error::kOk ||
        radio_.load_tx_frame(buf, n) != Error::kOk) {
      ++counters_.driver_errors;
      end_exchange(RangeStatus::kDriverError);
      return;
    }
    const Error e = radio_.start_tx_delayed(dx, true, ts_.t_final_tx);
    if (e == Error::kTxLate) {
      ++counters_.tx_late;
      end_exchange(RangeStatus::kTxLate);
      return;
    }
    if (e != Error::kOk) {
      ++counters_.driver_errors;
      end_exchange(RangeStatus::kDriverError);
      return;
    }
    final_pending_ = true;
    state_ = State::kWaitReport;
    return;
  }
  // kWaitReport
  ts_.t_poll_rx = m.t_poll_rx;
  ts_.t_answer_tx = m.t_answer_tx;
  ts_.t_final_rx = m.t_final_rx;
  AnchorRange& a = round_.anchors[current_];
  double tof = 0.0;
  if (!ds_twr_tof_ticks(ts_, tof)) {
    end_exchange(RangeStatus::kBadTimestamps);
    return;
  }
  // A negative time of flight (a Report with a wrong t3, say) or one beyond the room is no range.
  const double range_m = ticks_to_m(tof);
  if (!(range_m >= 0.0 && range_m <= params_.max_range_m)) {
    ++counters_.implausible;
    end_exchange(RangeStatus::kImplausible);
    return;
  }
  a.valid = true;
  a.range_m = range_m;
  a.ss_range_m = ticks_to_m(ss_twr_tof_ticks(ts_));
  a.ts = ts_;
  end_exchange(RangeStatus::kOk);
}

void TwrTag::step() {
  for (std::size_t i = 0; i < params_.max_events_per_step; ++i) {
    const Event ev = radio_.poll();
    if (ev.kind == EventKind::kNone) break;
    switch (ev.kind) {
      case EventKind::kTxDone:
        if (state_ == State::kWaitAnswer && !have_poll_tx_) {
          ts_.t_poll_tx = ev.timestamp;
          have_poll_tx_ = true;
        } else if (state_ == State::kWaitReport && final_pending_) {
          final_pending_ = false;
          if (ev.timestamp != ts_.t_final_tx) {
            ++counters_.tx_stamp_mismatch;
            ts_.t_final_tx = ev.timestamp;  // the chip's stamp is the truth
          }
        }
        break;
      case EventKind::kRxGood:
        if (state_ == State::kIdle) {
          reject(Reject::kUnexpected);
        } else {
          on_frame(radio_.rx_frame(), ev.length, ev.timestamp);
        }
        break;
      case EventKind::kError:
        ++counters_.driver_errors;
        if (state_ != State::kIdle) end_exchange(RangeStatus::kDriverError);
        return;
      default:  // every RX error and timeout: the driver has reset the receiver
        ++counters_.rx_errors;
        if (state_ == State::kWaitAnswer)
          end_exchange(RangeStatus::kNoAnswer);
        else if (state_ == State::kWaitReport)
          end_exchange(RangeStatus::kNoReport);
        break;
    }
  }
  if (state_ != State::kIdle && clock_.now_us() > deadline_us_) {
    ++counters_.watchdog;
    end_exchange(RangeStatus::kWatchdog);
  }
}

// ---- Anchor
// ---------------------------------------------------------------------------------------------

TwrAnchor::TwrAnchor(Dw1000& radio, hal::Clock& clock, const AnchorParams& params)
    : radio_(radio), clock_(clock), params_(params) {}

Error TwrAnchor::start() {
  state_ = State::kListen;
  const Error e = radio_.set_rx_timeout_us(0);
  if (e != Error::kOk) return e;
  return radio_.start_rx();
}

void TwrAnchor::listen() {
  state_ = State::kListen;
  if (radio_.start_rx() != Error::kOk) ++counters_.driver_errors;
}

void TwrAnchor::reject(Reject r) {
  ++counters_.rejected[static_cast<std::size_t>(r)];
}

void TwrAnchor::on_frame(const std::uint8_t* data, std::size_t len, std::uint64_t rx_stamp) {
  Message m;
  const std::uint16_t self = radio_.config().short_address;
  const Reject r = parse_message(data, len, radio_.config().pan_id, self, m);
  // A rejected frame leaves the state as it was: an exchange in progress still awaits its Final.
  if (r != Reject::kNone) {
    reject(r);
    if (radio_.start_rx() != Error::kOk) ++counters_.driver_errors;
    return;
  }
  if (m.type == MsgType::kPoll && m.mac.dst == self) {
    if (!seq_filter_.accept(m.mac.src, m.mac.seq)) {
      reject(Reject::kReplayed);
      if (radio_.start_rx() != Error::kOk) ++counters_.driver_errors;
      return;
    }
    ++counters_.exchanges;
    tag_ = m.mac.src;
    xid_ = m.xid;
    t_poll_rx_ = rx_stamp;
    Message a;
    a.mac.seq = seq_++;
    a.mac.pan_id = radio_.config().pan_id;
    a.mac.dst = tag_;
    a.mac.src = self;
    a.type = MsgType::kAnswer;
    a.xid = xid_;
    std::uint8_t buf[kMaxMacFrameLength];
    const std::size_t n = encode_message(a, buf, sizeof buf);
    const std::uint64_t dx = ts_add(rx_stamp, us_to_ticks(params_.answer_reply_delay_us));
    if (radio_.load_tx_frame(buf, n) != Error::kOk) {
      ++counters_.driver_errors;
      listen();
      return;
    }
    // t3 as the chip will stamp it: DX_TIME with bits 8..0 cleared, plus TX_ANTD.
    const Error e = radio_.start_tx_delayed(dx, true, t_answer_tx_);
    if (e != Error::kOk) {
      if (e == Error::kTxLate)
        ++counters_.tx_late;
      else
        ++counters_.driver_errors;
      listen();
      return;
    }
    answer_in_flight_ = true;
    deadline_us_ = clock_.now_us() + params_.final_timeout_us;
    state_ = State::kWaitFinal;
    return;
  }
  if (m.type == MsgType::kFinal && m.mac.dst == self) {
    if (state_ != State::kWaitFinal || m.mac.src != tag_) {
      reject(Reject::kUnexpected);
      if (radio_.start_rx() != Error::kOk) ++counters_.driver_errors;
      return;
    }
    if (m.xid != xid_ || !seq_filter_.accept(m.mac.src, m.mac.seq)) {
      reject(Reject::kReplayed);
      if (radio_.start_rx() != Error::kOk) ++counters_.driver_errors;
      return;
    }
    Message rep;
    rep.mac.seq = seq_++;
    rep.mac.pan_id = radio_.config().pan_id;
    rep.mac.dst = tag_;
    rep.mac.src = self;
    rep.type = MsgType::kReport;
    rep.xid = xid_;
    rep.t_poll_rx = t_poll_rx_;
    rep.t_answer_tx = t_answer_tx_;
    rep.t_final_rx = rx_stamp;
    std::uint8_t buf[kMaxMacFrameLength];
    const std::size_t n = encode_message(rep, buf, sizeof buf);
    if (radio_.load_tx_frame(buf, n) != Error::kOk || radio_.start_tx(false) != Error::kOk) {
      ++counters_.driver_errors;
      listen();
      return;
    }
    ++counters_.ranges_ok;
    state_ = State::kSendReport;
    return;
  }
  reject(Reject::kUnexpected);  // Answer/Report (tag messages), or broadcast Final
  if (radio_.start_rx() != Error::kOk) ++counters_.driver_errors;
}

void TwrAnchor::step() {
  for (std::size_t i = 0; i < params_.max_events_per_step; ++i) {
    const Event ev = radio_.poll();
    if (ev.kind == EventKind::kNone) break;
    switch (ev.kind) {
      case EventKind::kTxDone:
        if (answer_in_flight_) {
          answer_in_flight_ = false;
          if (ev.timestamp != t_answer_tx_) ++counters_.tx_stamp_mismatch;
        }
        if (state_ == State::kSendReport) listen();
        break;
      case EventKind::kRxGood:
        on_frame(radio_.rx_frame(), ev.length, ev.timestamp);
        break;
      case EventKind::kError:
        ++counters_.driver_errors;
        listen();
        return;
      default:  // RX error or timeout: the driver has reset the receiver; receive again (an
                // exchange in progress keeps waiting for its Final until the deadline)
        ++counters_.rx_errors;
        if (radio_.start_rx() != Error::kOk) ++counters_.driver_errors;
        break;
    }
  }
  if (state_ == State::kWaitFinal && clock_.now_us() > deadline_us_) {
    ++counters_.watchdog;
    ++counters_.gaps;
    state_ = State::kListen;  // the receiver is still on: just forget the exchange
  }
}

}  // namespace bracelet::dw1000
