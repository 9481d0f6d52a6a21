#include "parser_fuzz.hpp"

#include <stdlib.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bracelet/hal/replay/trace.hpp"
#include "bracelet/linux/config.hpp"
#include "io/imu_recording.hpp"
#include "io/json.hpp"
#include "sim/recording.hpp"
#include "tag/tag_recording.hpp"
#include "uwb/rcv_data.hpp"

namespace bracelet::fuzz {

namespace {

namespace fs = std::filesystem;

void remove_work_dir();

/// This process's temporary directory, made on first use and removed at exit (never destroyed
/// itself: the exit handler runs after the statics' destructors).
const std::string& work_dir() {
  static const std::string* dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    auto* pattern =
        new std::string(std::string(tmp && *tmp ? tmp : "/tmp") + "/bracelet-fuzz-XXXXXX");
    if (mkdtemp(pattern->data()) == nullptr) __builtin_trap();
    std::atexit(remove_work_dir);
    return pattern;
  }();
  return *dir;
}

void remove_work_dir() {
  std::error_code ec;
  fs::remove_all(work_dir(), ec);
}

std::string text_of(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

void write_file(const std::string& path, const std::string& bytes) {
  // A new file rather than a truncated one: truncating costs milliseconds on some file systems.
  std::error_code ec;
  fs::remove(path, ec);
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!f) __builtin_trap();
}

/// The input split at lines "====" (see parser_fuzz.hpp).
std::vector<std::string> parts_of(const std::string& text) {
  std::vector<std::string> parts;
  const std::string sep = "\n====\n";
  std::size_t start = 0;
  for (;;) {
    const std::size_t at = text.find(sep, start);
    if (at == std::string::npos) {
      parts.push_back(text.substr(start));
      return parts;
    }
    parts.push_back(text.substr(start, at - start + 1));  // keeps the line's newline
    start = at + sep.size();
  }
}

/// A folder in the work directory holding `names[i]` = parts[i] (no file for a missing part). The
/// folder is kept from call to call (making and removing it costs milliseconds), its files not.
std::string folder_of(const char* folder, const std::vector<std::string>& names,
                      const std::vector<std::string>& parts) {
  const std::string dir = work_dir() + "/" + folder;
  std::error_code ec;
  fs::create_directories(dir, ec);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i < parts.size()) {
      write_file(dir + "/" + names[i], parts[i]);
    } else {
      fs::remove(dir + "/" + names[i], ec);
    }
  }
  return dir;
}

/// A parser that refuses must say why.
bool verdict(bool ok, const std::string& error) {
  if (!ok && error.empty()) __builtin_trap();
  return ok;
}

}  // namespace

bool fuzz_trace(const std::uint8_t* data, std::size_t size) {
  hal::replay::Trace t;
  std::string err;
  if (!verdict(hal::replay::parse_trace(text_of(data, size), "fuzz.trace", t, err), err))
    return false;
  // What it accepted it writes back in a form it reads to the same trace.
  const std::string once = hal::replay::format_trace(t);
  hal::replay::Trace back;
  if (!hal::replay::parse_trace(once, "formatted", back, err)) __builtin_trap();
  if (back.records.size() != t.records.size()) __builtin_trap();
  if (hal::replay::format_trace(back) != once) __builtin_trap();
  return true;
}

/// The input as an IMU recording file named by `suffix` (the loader picks the reader by it).
bool load_imu_as(const char* suffix, const std::uint8_t* data, std::size_t size) {
  const std::string path = work_dir() + "/in" + suffix;
  write_file(path, text_of(data, size));
  hostsim::ImuRecording rec;
  std::string err;
  return verdict(hostsim::load_imu_recording(path, rec, err), err);
}

bool fuzz_csv(const std::uint8_t* data, std::size_t size) {
  return load_imu_as(".csv", data, size);
}

bool fuzz_json(const std::uint8_t* data, std::size_t size) {
  hostsim::Json j;
  std::string err;
  if (!verdict(hostsim::Json::parse(text_of(data, size), "fuzz.json", j, err), err)) return false;
  // Dumped, it parses to the same value (dumped again: the same text).
  const std::string once = j.dump();
  hostsim::Json back;
  if (!hostsim::Json::parse(once, "dumped", back, err)) __builtin_trap();
  if (back.dump() != once) __builtin_trap();
  return true;
}

bool fuzz_mat(const std::uint8_t* data, std::size_t size) {
  return load_imu_as(".mat", data, size);
}

bool fuzz_rcv_uwb(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> names = {"anchor.yaml", "gt.csv"};
  for (int k = 1; k <= 8; ++k) names.push_back("anchor_" + std::to_string(k) + ".csv");
  const std::string dir = folder_of("rcv", names, parts_of(text_of(data, size)));
  hostsim::RcvSequence seq;
  std::string err;
  return verdict(hostsim::load_rcv_sequence(dir, seq, err), err);
}

bool fuzz_recording(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::string> names = {
      "anchors.csv",       "arm.json",        "imu_upper_arm.csv", "imu_forearm.csv",
      "uwb_upper_arm.csv", "uwb_forearm.csv", "reference.csv"};
  const std::string dir = folder_of("recording", names, parts_of(text_of(data, size)));
  hostsim::Recording rec;
  std::string err;
  if (!verdict(hostsim::read_recording(dir, rec, err), err)) return false;
  (void)verdict(hostsim::check_imu_streams_paired(rec, err), err);
  return true;
}

bool fuzz_tag_recording(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::string> names = {"anchors.csv", "imu_tag.csv", "uwb_tag.csv",
                                          "reference.csv", "tag.json"};
  const std::string dir = folder_of("tag_recording", names, parts_of(text_of(data, size)));
  hostsim::TagRecording rec;
  std::string err;
  return verdict(hostsim::read_tag_recording(dir, rec, err), err);
}

bool fuzz_config(const std::uint8_t* data, std::size_t size) {
  linux_node::NodeConfig cfg;
  std::string err;
  return verdict(linux_node::parse_config(text_of(data, size), "fuzz.conf", cfg, err), err);
}

}  // namespace bracelet::fuzz
