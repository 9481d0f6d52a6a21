#include "bracelet/hal/text/text_file.hpp"

#include <lzma.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace bracelet::hal::text {

namespace {

bool ends_with(const std::string& p, const char* suffix) {
  const std::size_t n = std::strlen(suffix);
  return p.size() >= n && p.compare(p.size() - n, n, suffix) == 0;
}

bool ends_with_gz(const std::string& p) {
  return ends_with(p, ".gz");
}

/// Runs `strm` over `in` to the end, appending to `out`. False on a codec error, or with
/// `too_big` set when `out` would grow past `max_bytes`.
bool lzma_run(lzma_stream& strm, const std::string& in, std::string& out, lzma_ret& ret,
              std::size_t max_bytes, bool& too_big) {
  too_big = false;
  strm.next_in = reinterpret_cast<const std::uint8_t*>(in.data());
  strm.avail_in = in.size();
  std::uint8_t buf[1 << 16];
  for (;;) {
    strm.next_out = buf;
    strm.avail_out = sizeof buf;
    ret = lzma_code(&strm, LZMA_FINISH);
    const std::size_t n = sizeof buf - strm.avail_out;
    if (n > max_bytes - out.size()) {
      too_big = true;
      return false;
    }
    out.append(reinterpret_cast<const char*>(buf), n);
    if (ret == LZMA_STREAM_END) return true;
    if (ret != LZMA_OK) return false;
  }
}

std::string too_big_message(const std::string& path, std::size_t max_bytes, bool compressed) {
  return path + ": more than " + std::to_string(max_bytes) + " bytes" +
         (compressed ? " after decompression" : "") + " (the limit of the text readers)";
}

bool read_raw(const std::string& path, std::string& out, std::string& error,
              std::size_t max_bytes) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    error = path + ": cannot open (" + std::strerror(errno) + ")";
    return false;
  }
  char buf[1 << 16];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
    if (n > max_bytes - out.size()) {
      std::fclose(f);
      error = too_big_message(path, max_bytes, false);
      return false;
    }
    out.append(buf, n);
  }
  const bool bad = std::ferror(f) != 0;
  std::fclose(f);
  if (bad) {
    error = path + ": read failed";
    return false;
  }
  return true;
}

}  // namespace

bool read_text_file(const std::string& path, std::string& out, std::string& error,
                    std::size_t max_bytes) {
  out.clear();
  if (ends_with(path, ".xz")) {
    std::string raw;
    if (!read_raw(path, raw, error, max_bytes)) return false;
    lzma_stream strm = LZMA_STREAM_INIT;
    lzma_ret ret = lzma_stream_decoder(&strm, UINT64_MAX, 0);
    bool too_big = false;
    const bool ok = ret == LZMA_OK && lzma_run(strm, raw, out, ret, max_bytes, too_big);
    lzma_end(&strm);
    if (too_big) {
      out.clear();
      error = too_big_message(path, max_bytes, true);
      return false;
    }
    if (!ok) {
      error = path + ": not a valid .xz file (liblzma error " + std::to_string(ret) + ")";
      return false;
    }
    return true;
  }
  gzFile f = gzopen(path.c_str(), "rb");
  if (f == nullptr) {
    error = path + ": cannot open (" + std::strerror(errno) + ")";
    return false;
  }
  char buf[1 << 16];
  for (;;) {
    const int n = gzread(f, buf, sizeof buf);
    if (n < 0) {
      int code = 0;
      error = path + ": read failed (" + gzerror(f, &code) + ")";
      gzclose(f);
      return false;
    }
    if (n == 0) break;
    if (static_cast<std::size_t>(n) > max_bytes - out.size()) {
      const bool compressed = gzdirect(f) == 0;
      gzclose(f);
      out.clear();
      error = too_big_message(path, max_bytes, compressed);
      return false;
    }
    out.append(buf, static_cast<std::size_t>(n));
  }
  if (gzclose(f) != Z_OK) {
    error = path + ": truncated or corrupt compressed data";
    return false;
  }
  return true;
}

bool write_text_file(const std::string& path, const std::string& text, std::string& error) {
  if (ends_with(path, ".xz")) {
    std::string packed;
    lzma_stream strm = LZMA_STREAM_INIT;
    lzma_ret ret = lzma_easy_encoder(&strm, 6, LZMA_CHECK_CRC64);
    bool too_big = false;  // never: the output of compressing a string fits a string
    const bool ok = ret == LZMA_OK && lzma_run(strm, text, packed, ret, packed.max_size(), too_big);
    lzma_end(&strm);
    if (!ok) {
      error = path + ": compression failed (liblzma error " + std::to_string(ret) + ")";
      return false;
    }
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr) {
      error = path + ": cannot create (" + std::strerror(errno) + ")";
      return false;
    }
    const bool wrote = std::fwrite(packed.data(), 1, packed.size(), f) == packed.size();
    if (std::fclose(f) != 0 || !wrote) {
      error = path + ": write failed";
      return false;
    }
    return true;
  }
  gzFile f = gzopen(path.c_str(), ends_with_gz(path) ? "wb9" : "wbT");
  if (f == nullptr) {
    error = path + ": cannot create (" + std::strerror(errno) + ")";
    return false;
  }
  std::size_t done = 0;
  while (done < text.size()) {
    const std::size_t chunk = std::min<std::size_t>(text.size() - done, 1u << 20);
    const int n = gzwrite(f, text.data() + done, static_cast<unsigned>(chunk));
    if (n <= 0) {
      gzclose(f);
      error = path + ": write failed";
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  if (gzclose(f) != Z_OK) {
    error = path + ": write failed";
    return false;
  }
  return true;
}

}  // namespace bracelet::hal::text
