// Whole-file text I/O that is transparent to compression: a path ending in ".xz" is read and
// written with liblzma (preset 6), one ending in ".gz" is written with zlib, and every other file
// is read through zlib (which passes uncompressed files through unchanged). The bundled node traces
// are .xz: a 63 s two-unit trace is 13 MB as text, 1.6 MB gzip-compressed and 0.7 MB as xz.
#pragma once

#include <string>

namespace bracelet::hostsim {

/// Reads the whole file (xz by its name, else gzip or plain). False with `error` naming the path.
bool read_text_file(const std::string& path, std::string& out, std::string& error);
/// Writes `text` (xz for ".xz", gzip level 9 for ".gz", else plain). False with `error` naming the
/// path.
bool write_text_file(const std::string& path, const std::string& text, std::string& error);

}  // namespace bracelet::hostsim
