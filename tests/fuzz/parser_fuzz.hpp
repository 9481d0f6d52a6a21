// One fuzz input through each parser of outside input, as the program that reads such a file
// would see it. Shared by the libFuzzer targets (fuzz_main.cpp, clang, one binary per entry) and
// the GoogleTest that replays the committed corpora (test_fuzz_corpus.cpp), so the regular suite
// and its ASan/UBSan build run the same code on them.
//
// Each entry returns whether the parser accepted the input. Checked properties (a violation traps):
// an accepted trace or JSON text formats back into text the parser reads to the same form; a
// rejected input came with an error message. Entries whose parser reads files (the IMU recording
// loaders, the rcv_uwb and recording folders) write the input into a private temporary directory
// first ($TMPDIR, removed at exit); the
// folder entries split the input at lines "====" into the folder's files, in a fixed order:
//   rcv_uwb    anchor.yaml, gt.csv, anchor_1.csv, anchor_2.csv, ...
//   recording  anchors.csv, arm.json, imu_upper_arm.csv, imu_forearm.csv, uwb_upper_arm.csv,
//              uwb_forearm.csv, reference.csv
//   tag_recording  anchors.csv, imu_tag.csv, uwb_tag.csv, reference.csv, tag.json
// (a part that is not there is a file that is not there).
#pragma once

#include <cstddef>
#include <cstdint>

namespace bracelet::fuzz {

bool fuzz_trace(const std::uint8_t* data, std::size_t size);          ///< hal/replay parse_trace
bool fuzz_csv(const std::uint8_t* data, std::size_t size);            ///< .csv load_imu_recording
bool fuzz_json(const std::uint8_t* data, std::size_t size);           ///< host-sim Json::parse
bool fuzz_mat(const std::uint8_t* data, std::size_t size);            ///< .mat load_imu_recording
bool fuzz_rcv_uwb(const std::uint8_t* data, std::size_t size);        ///< load_rcv_sequence
bool fuzz_recording(const std::uint8_t* data, std::size_t size);      ///< read_recording
bool fuzz_config(const std::uint8_t* data, std::size_t size);         ///< bracelet parse_config
bool fuzz_tag_recording(const std::uint8_t* data, std::size_t size);  ///< read_tag_recording

}  // namespace bracelet::fuzz
