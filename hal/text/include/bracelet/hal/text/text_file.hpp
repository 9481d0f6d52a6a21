// Whole-file text I/O that is transparent to compression: a path ending in ".xz" is read and
// written with liblzma (preset 6), one ending in ".gz" is written with zlib, and every other file
// is read through zlib (which passes uncompressed files through unchanged). The bundled node traces
// are .xz: a 63 s two-unit trace is 13 MB as text, 1.6 MB gzip-compressed and 0.7 MB as xz.
// Reading is bounded: a file (or what it decompresses to) larger than the limit is an error that
// says so, never an allocation until the memory runs out (a 1.5 MB gzip file can hold 1.5 GB).
#pragma once

#include <cstddef>
#include <string>

namespace bracelet::hal::text {

/// Largest text read_text_file() takes by default, after decompression [bytes]: 512 MiB, a 40 min
/// two-unit node trace.
inline constexpr std::size_t kMaxTextBytes = std::size_t{512} << 20;

/// Reads the whole file (xz by its name, else gzip or plain). False with `error` naming the path
/// when it cannot be read, is corrupt, or holds more than `max_bytes` (after decompression).
bool read_text_file(const std::string& path, std::string& out, std::string& error,
                    std::size_t max_bytes = kMaxTextBytes);
/// Writes `text` (xz for ".xz", gzip level 9 for ".gz", else plain). False with `error` naming the
/// path.
bool write_text_file(const std::string& path, const std::string& text, std::string& error);

}  // namespace bracelet::hal::text
