#include "io/imu_recording.hpp"

#include <matio.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

#include "io/csv.hpp"
#include "io/text_file.hpp"

namespace bracelet::hostsim {
namespace {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string stem_of(const std::string& path) {
  std::string base = path.substr(path.find_last_of('/') + 1);
  const auto dot = base.find_last_of('.');
  return dot == std::string::npos ? base : base.substr(0, dot);
}

const char* class_name(matio_classes c) {
  switch (c) {
    case MAT_C_CELL:
      return "a cell array";
    case MAT_C_STRUCT:
      return "a struct";
    case MAT_C_OBJECT:
      return "an object";
    case MAT_C_CHAR:
      return "a char array";
    case MAT_C_SPARSE:
      return "a sparse matrix";
    case MAT_C_FUNCTION:
      return "a function handle";
    case MAT_C_OPAQUE:
      return "an opaque object";
    case MAT_C_INT64:
    case MAT_C_UINT64:
      return "a 64-bit integer matrix";
    default:
      return "not a numeric matrix";
  }
}

// The element type a numeric class is read as, MAT_T_UNKNOWN for any other class.
matio_types numeric_type(matio_classes c) {
  switch (c) {
    case MAT_C_DOUBLE:
      return MAT_T_DOUBLE;
    case MAT_C_SINGLE:
      return MAT_T_SINGLE;
    case MAT_C_INT8:
      return MAT_T_INT8;
    case MAT_C_UINT8:
      return MAT_T_UINT8;
    case MAT_C_INT16:
      return MAT_T_INT16;
    case MAT_C_UINT16:
      return MAT_T_UINT16;
    case MAT_C_INT32:
      return MAT_T_INT32;
    case MAT_C_UINT32:
      return MAT_T_UINT32;
    default:
      return MAT_T_UNKNOWN;
  }
}

// Reads the real numeric matrix `name` of shape rows x cols (rows = 0: any, up to kMaxImuSamples)
// into column-major `data`. The class, rank, shape and complex flag are checked on the header
// (Mat_VarReadInfo) before any data is read, and the size against the file's: deflate packs at
// most 1032 bytes into one, so a field claiming more data than that is refused before it is
// allocated.
bool read_matrix(mat_t* mat, const std::string& file, std::uint64_t file_bytes, const char* name,
                 std::size_t rows, std::size_t cols, std::vector<double>& data, std::size_t& n_rows,
                 std::string& error) {
  const std::string field = file + ": field '" + name + "'";
  VarPtr info(Mat_VarReadInfo(mat, name));
  if (!info) {
    error = file + ": missing field '" + name + "'";
    return false;
  }
  if (numeric_type(info->class_type) == MAT_T_UNKNOWN) {
    error = field + " is " + class_name(info->class_type) + ", expected a real numeric matrix";
    return false;
  }
  if (info->isComplex) {
    error = field + " is complex, expected a real numeric matrix";
    return false;
  }
  if (info->rank != 2 || info->dims == nullptr) {
    error = field + " has " + std::to_string(info->rank) + " dimensions, expected a matrix";
    return false;
  }
  const std::size_t r = info->dims[0], c = info->dims[1];
  if ((rows != 0 && r != rows) || c != cols) {
    std::ostringstream os;
    os << field << " has shape " << r << " x " << c << ", expected "
       << (rows ? std::to_string(rows) : std::string("N")) << " x " << cols;
    error = os.str();
    return false;
  }
  if (r > kMaxImuSamples) {
    error = field + " has " + std::to_string(r) + " rows, more than the limit of " +
            std::to_string(kMaxImuSamples) + " samples";
    return false;
  }
  const std::size_t count = r * c;
  if (static_cast<std::uint64_t>(count) > 1032 * file_bytes + 4096) {
    error = field + " claims " + std::to_string(count) + " elements, more than a " +
            std::to_string(file_bytes) + "-byte file can hold";
    return false;
  }
  VarPtr v(Mat_VarRead(mat, name));
  const matio_types type = numeric_type(info->class_type);
  if (!v || v->class_type != info->class_type || v->isComplex || v->rank != 2 ||
      v->dims == nullptr || v->dims[0] != r || v->dims[1] != c || v->data_type != type ||
      (count > 0 &&
       (v->data == nullptr || v->nbytes / static_cast<std::size_t>(Mat_SizeOf(type)) < count))) {
    error = field + " could not be read as the " + std::to_string(r) + " x " + std::to_string(c) +
            " matrix its header declares";
    return false;
  }
  data.resize(count);
  auto copy = [&](auto* p) {
    for (std::size_t k = 0; k < count; ++k) data[k] = static_cast<double>(p[k]);
  };
  switch (type) {
    case MAT_T_DOUBLE:
      copy(static_cast<const double*>(v->data));
      break;
    case MAT_T_SINGLE:
      copy(static_cast<const float*>(v->data));
      break;
    case MAT_T_INT8:
      copy(static_cast<const std::int8_t*>(v->data));
      break;
    case MAT_T_UINT8:
      copy(static_cast<const std::uint8_t*>(v->data));
      break;
    case MAT_T_INT16:
      copy(static_cast<const std::int16_t*>(v->data));
      break;
    case MAT_T_UINT16:
      copy(static_cast<const std::uint16_t*>(v->data));
      break;
    case MAT_T_INT32:
      copy(static_cast<const std::int32_t*>(v->data));
      break;
    default:  // MAT_T_UINT32, the only numeric type left
      copy(static_cast<const std::uint32_t*>(v->data));
      break;
  }
  n_rows = r;
  return true;
}

void count_nonfinite(ImuRecording& rec) {
  rec.nonfinite_gyr = rec.nonfinite_acc = rec.nonfinite_mag = 0;
  for (std::size_t i = 0; i < rec.size(); ++i) {
    if (!rec.gyr_rad_s[i].allFinite()) ++rec.nonfinite_gyr;
    if (!rec.acc_m_s2[i].allFinite()) ++rec.nonfinite_acc;
    if (!rec.mag_uT[i].allFinite()) ++rec.nonfinite_mag;
  }
}

// ---- The MAT5 layout, checked before matio reads a byte: libmatio sizes its allocations from the
// file's tags and dimensions (a name length of 2^29 in a 600-byte file cost 2.6 s and 0.5 GB), so
// every tag must fit in what holds it, a compressed element must unpack to at most 1032 bytes per
// byte (deflate's limit), and a cell or struct must hold the elements its dimensions promise.
// (MAT5: a 128-byte header, then data elements, each an 8-byte tag [type, bytes] or a 4-byte
// "small" tag; miMATRIX (14) holds sub-elements; miCOMPRESSED (15) a zlib stream of one element.)

constexpr std::uint32_t kMiInt8 = 1, kMiInt32 = 5, kMiUint32 = 6, kMiMatrix = 14,
                        kMiCompressed = 15;
constexpr int kMatMaxDepth = 16;

struct Mat5Reader {
  bool swap = false;  // the file's byte order is not this machine's

  std::uint32_t u32(const unsigned char* p) const {
    const std::uint32_t v =
        static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
        static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
    return swap ? __builtin_bswap32(v) : v;
  }

  /// One tag at p (avail bytes left): its type, the data's offset and length, the whole element's
  /// length (padded to 8 unless `unpadded`). False when it does not fit.
  bool tag(const unsigned char* p, std::size_t avail, std::uint32_t& type, std::size_t& data_at,
           std::size_t& data_len, std::size_t& total) const {
    if (avail < 8) return false;
    const std::uint32_t t = u32(p);
    if ((t >> 16) != 0) {  // small data element: 2 bytes type, 2 bytes length, 4 bytes data
      type = t & 0xFFFFu;
      data_at = 4;
      data_len = t >> 16;
      total = 8;
      return data_len <= 4;
    }
    type = t;
    data_at = 8;
    data_len = u32(p + 4);
    if (data_len > avail - 8) return false;
    total = type == kMiCompressed
                ? 8 + data_len
                : std::min<std::size_t>(avail, 8 + ((data_len + 7) & ~std::size_t{7}));
    return true;
  }

  /// The sub-elements of an miMATRIX's data.
  bool matrix(const unsigned char* p, std::size_t n, int depth, std::string& why) const {
    if (depth > kMatMaxDepth) return why = "arrays nested too deep", false;
    std::size_t at = 0;
    int k = 0;
    std::uint32_t cls = 0;
    std::uint64_t elements = 1, field_name_len = 0, fields = 0, nested = 0;
    while (at < n) {
      std::uint32_t type = 0;
      std::size_t d = 0, len = 0, total = 0;
      if (!tag(p + at, n - at, type, d, len, total))
        return why = "a tag inside an array runs past it", false;
      const unsigned char* data = p + at + d;
      if (k == 0) {  // array flags: class in the low byte
        if (type != kMiUint32 || len != 8) return why = "an array without its flags", false;
        cls = u32(data) & 0xFFu;
      } else if (k == 1) {  // dimensions
        if (type != kMiInt32 || len % 4 != 0 || len < 8)
          return why = "an array without its dimensions", false;
        for (std::size_t i = 0; i < len; i += 4) {
          const std::uint32_t dim = u32(data + i);
          if (dim != 0 && elements > (std::uint64_t{1} << 40) / dim)
            return why = "an array's dimensions multiply past 2^40 elements", false;
          elements *= dim;
        }
      } else if (k == 2) {  // name
        if (type != kMiInt8) return why = "an array without its name", false;
      } else if ((cls == 2 || cls == 3) && k == (cls == 3 ? 4 : 3)) {  // struct: field name length
        if (type != kMiInt32 || len != 4)
          return why = "a struct without its field name length", false;
        field_name_len = u32(data);
      } else if ((cls == 2 || cls == 3) && k == (cls == 3 ? 5 : 4)) {  // struct: field names
        if (field_name_len == 0 && len != 0) return why = "struct field names of length 0", false;
        fields = field_name_len ? len / field_name_len : 0;
      } else if (type == kMiMatrix) {
        ++nested;
        if (!matrix(data, len, depth + 1, why)) return false;
      }
      at += total;
      ++k;
    }
    if (k < 3) return why = "an array without flags, dimensions and name", false;
    // A cell array holds one array per element, a struct one per element and field.
    if (cls == 1 && nested != elements)
      return why = "a cell array that does not hold its cells", false;
    if ((cls == 2 || cls == 3) && nested != elements * fields)
      return why = "a struct that does not hold its fields", false;
    return true;
  }

  /// An element at the top level (or unpacked from miCOMPRESSED).
  bool element(std::uint32_t type, const unsigned char* data, std::size_t len, int depth,
               std::string& why) const {
    if (type == kMiMatrix) return matrix(data, len, depth, why);
    if (type != kMiCompressed) return true;  // other top-level elements: skipped by matio too
    if (depth > 0) return why = "a compressed element inside a compressed one", false;
    const std::size_t cap = 1032 * len + 64;
    std::string out;
    z_stream z{};
    if (inflateInit(&z) != Z_OK) return why = "zlib", false;
    z.next_in = const_cast<Bytef*>(data);
    z.avail_in = static_cast<uInt>(len);
    unsigned char buf[1 << 14];
    int ret = Z_OK;
    while (ret == Z_OK) {
      z.next_out = buf;
      z.avail_out = sizeof buf;
      ret = inflate(&z, Z_NO_FLUSH);
      const std::size_t got = sizeof buf - z.avail_out;
      if (got > cap - out.size()) {
        inflateEnd(&z);
        return why = "a compressed element that unpacks past 1032 bytes per byte", false;
      }
      out.append(reinterpret_cast<const char*>(buf), got);
      if (ret == Z_BUF_ERROR && got > 0) ret = Z_OK;  // more output to come
    }
    inflateEnd(&z);
    if (ret != Z_STREAM_END) return why = "a compressed element that does not unpack", false;
    const auto* u = reinterpret_cast<const unsigned char*>(out.data());
    std::uint32_t t = 0;
    std::size_t d = 0, n = 0, total = 0;
    if (!tag(u, out.size(), t, d, n, total))
      return why = "a compressed element whose tag runs past its data", false;
    return element(t, u + d, n, depth + 1, why);
  }
};

// The layout check of a MAT5 file's bytes; false with `why` for what does not fit.
bool mat5_layout_ok(const std::string& bytes, std::string& why) {
  if (bytes.size() < 128) return why = "shorter than the 128-byte MAT5 header", false;
  Mat5Reader r;
  if (bytes[126] == 'M' && bytes[127] == 'I') {
    r.swap = true;
  } else if (!(bytes[126] == 'I' && bytes[127] == 'M')) {
    return why = "no MAT5 byte-order mark (\"IM\" or \"MI\" at byte 126)", false;
  }
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  std::size_t at = 128;
  while (at < bytes.size()) {
    std::uint32_t type = 0;
    std::size_t d = 0, len = 0, total = 0;
    if (!r.tag(p + at, bytes.size() - at, type, d, len, total)) {
      why = "the element at byte " + std::to_string(at) + " runs past the end of the file";
      return false;
    }
    if (!r.element(type, p + at + d, len, 0, why)) {
      why = "the element at byte " + std::to_string(at) + ": " + why;
      return false;
    }
    at += total;
  }
  return true;
}

bool load_mat(const std::string& path, ImuRecording& out, std::string& error) {
  std::string file;
  {
    std::ifstream f(path, std::ios::binary);
    if (!f) {
      error = path + ": cannot open (" + std::strerror(errno) + ")";
      return false;
    }
    char buf[1 << 16];
    while (f.read(buf, sizeof buf) || f.gcount() > 0) {
      if (file.size() > kMaxTextBytes) {
        error = path + ": more than " + std::to_string(kMaxTextBytes) + " bytes";
        return false;
      }
      file.append(buf, static_cast<std::size_t>(f.gcount()));
    }
  }
  std::string why;
  if (!mat5_layout_ok(file, why)) {
    error = path + ": not a readable MATLAB 5 file (" + why + ")";
    return false;
  }
  const auto bytes = static_cast<std::uint64_t>(file.size());
  MatPtr mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) {
    error = path + ": cannot open as a MATLAB 5 file";
    return false;
  }
  std::vector<double> gyr, acc, mag, quat, mov, rate;
  std::size_t n = 0, n2 = 0;
  if (!read_matrix(mat.get(), path, bytes, "imu_gyr", 0, 3, gyr, n, error)) return false;
  if (n == 0) {
    error = path + ": field 'imu_gyr' has no rows";
    return false;
  }
  if (!read_matrix(mat.get(), path, bytes, "imu_acc", n, 3, acc, n2, error)) return false;
  if (!read_matrix(mat.get(), path, bytes, "imu_mag", n, 3, mag, n2, error)) return false;
  if (!read_matrix(mat.get(), path, bytes, "sampling_rate", 1, 1, rate, n2, error)) return false;
  if (!(rate[0] > 0.0) || !std::isfinite(rate[0])) {
    error = path + ": sampling_rate is not a positive number";
    return false;
  }
  // The reference and the movement mask are optional for `orient`, required for evaluation.
  {
    VarPtr probe(Mat_VarReadInfo(mat.get(), "opt_quat"));
    if (probe && !read_matrix(mat.get(), path, bytes, "opt_quat", n, 4, quat, n2, error))
      return false;
  }
  {
    VarPtr probe(Mat_VarReadInfo(mat.get(), "movement"));
    if (probe && !read_matrix(mat.get(), path, bytes, "movement", n, 1, mov, n2, error))
      return false;
  }
  out = ImuRecording{};
  out.name = stem_of(path);
  out.path = path;
  out.rate_hz = rate[0];
  out.t_s.resize(n);
  out.gyr_rad_s.resize(n);
  out.acc_m_s2.resize(n);
  out.mag_uT.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.t_s[i] = static_cast<double>(i) / out.rate_hz;
    out.gyr_rad_s[i] = {gyr[i], gyr[n + i], gyr[2 * n + i]};
    out.acc_m_s2[i] = {acc[i], acc[n + i], acc[2 * n + i]};
    out.mag_uT[i] = {mag[i], mag[n + i], mag[2 * n + i]};
  }
  if (!quat.empty()) {
    out.ref_q_nav_body.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      out.ref_q_nav_body[i] = {quat[i], quat[n + i], quat[2 * n + i], quat[3 * n + i]};
    }
  }
  if (!mov.empty()) {
    out.movement.resize(n);
    for (std::size_t i = 0; i < n; ++i) out.movement[i] = mov[i] > 0.5 ? 1 : 0;
  }
  count_nonfinite(out);
  return true;
}

bool load_csv(const std::string& path, ImuRecording& out, std::string& error) {
  CsvReader csv;
  if (!csv.open(path, error)) return false;
  static const char* kRequired[] = {"t_s", "gx", "gy", "gz", "ax", "ay", "az", "mx", "my", "mz"};
  int col[10];
  for (int k = 0; k < 10; ++k) {
    col[k] = csv.column(kRequired[k]);
    if (col[k] < 0) {
      error = path + ":1: missing column '" + kRequired[k] +
              "' (expected t_s,gx,gy,gz,ax,ay,az,mx,my,mz)";
      return false;
    }
  }
  const int cq[4] = {csv.column("qw"), csv.column("qx"), csv.column("qy"), csv.column("qz")};
  const bool has_q = cq[0] >= 0 && cq[1] >= 0 && cq[2] >= 0 && cq[3] >= 0;
  const int cmov = csv.column("movement");
  out = ImuRecording{};
  out.name = stem_of(path);
  out.path = path;
  std::vector<double> row;
  while (csv.next(row, error)) {
    double v[10];
    for (int k = 0; k < 10; ++k) v[k] = row[col[k]];
    if (!std::isfinite(v[0])) {
      error = path + ":" + std::to_string(csv.line()) + ": t_s is not a finite number";
      return false;
    }
    if (!out.t_s.empty() && !(v[0] > out.t_s.back())) {
      error = path + ":" + std::to_string(csv.line()) + ": t_s does not increase";
      return false;
    }
    if (out.t_s.size() >= kMaxImuSamples) {
      error = path + ":" + std::to_string(csv.line()) + ": more than the limit of " +
              std::to_string(kMaxImuSamples) + " samples";
      return false;
    }
    out.t_s.push_back(v[0]);
    out.gyr_rad_s.emplace_back(v[1], v[2], v[3]);
    out.acc_m_s2.emplace_back(v[4], v[5], v[6]);
    out.mag_uT.emplace_back(v[7], v[8], v[9]);
    if (has_q) out.ref_q_nav_body.emplace_back(row[cq[0]], row[cq[1]], row[cq[2]], row[cq[3]]);
    if (cmov >= 0) out.movement.push_back(row[cmov] > 0.5 ? 1 : 0);
  }
  if (!error.empty()) return false;
  if (out.size() < 2) {
    error = path + ": fewer than 2 samples";
    return false;
  }
  // Rate from the median sample interval.
  std::vector<double> d(out.size() - 1);
  for (std::size_t i = 1; i < out.size(); ++i) d[i - 1] = out.t_s[i] - out.t_s[i - 1];
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  out.rate_hz = 1.0 / d[d.size() / 2];
  count_nonfinite(out);
  return true;
}

}  // namespace

bool load_imu_recording(const std::string& path, ImuRecording& out, std::string& error) {
  error.clear();
  if (ends_with(path, ".mat")) return load_mat(path, out, error);
  if (ends_with(path, ".csv")) return load_csv(path, out, error);
  error = path + ": unknown input type (expected a BROAD .mat trial or a .csv of samples)";
  return false;
}

bool write_broad_mat(const std::string& path, const ImuRecording& rec, std::string& error) {
  MatPtr mat(Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5));
  if (!mat) {
    error = path + ": cannot create";
    return false;
  }
  const std::size_t n = rec.size();
  auto put = [&](const char* name, std::size_t cols, auto get) {
    std::vector<double> data(n * cols);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t c = 0; c < cols; ++c) data[c * n + i] = get(i, c);
    size_t dims[2] = {n, cols};
    VarPtr v(Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data.data(), 0));
    return v && Mat_VarWrite(mat.get(), v.get(), MAT_COMPRESSION_ZLIB) == 0;
  };
  bool ok = put("imu_gyr", 3, [&](std::size_t i, std::size_t c) { return rec.gyr_rad_s[i](c); }) &&
            put("imu_acc", 3, [&](std::size_t i, std::size_t c) { return rec.acc_m_s2[i](c); }) &&
            put("imu_mag", 3, [&](std::size_t i, std::size_t c) { return rec.mag_uT[i](c); });
  if (ok && rec.has_reference())
    ok = put("opt_quat", 4, [&](std::size_t i, std::size_t c) { return rec.ref_q_nav_body[i](c); });
  if (ok && !rec.movement.empty())
    ok = put("movement", 1, [&](std::size_t i, std::size_t) { return double(rec.movement[i]); });
  if (ok) {
    double r = rec.rate_hz;
    size_t dims[2] = {1, 1};
    VarPtr v(Mat_VarCreate("sampling_rate", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &r, 0));
    ok = v && Mat_VarWrite(mat.get(), v.get(), MAT_COMPRESSION_NONE) == 0;
  }
  if (!ok) error = path + ": write failed";
  return ok;
}

namespace {
Eigen::Vector4d slerp(const Eigen::Vector4d& a, Eigen::Vector4d b, double u) {
  double d = a.dot(b);
  if (d < 0) {
    b = -b;
    d = -d;
  }
  if (d > 0.9995) return (a + u * (b - a)).normalized();
  const double th = std::acos(std::min(1.0, d));
  return (std::sin((1 - u) * th) * a + std::sin(u * th) * b) / std::sin(th);
}
}  // namespace

bool resample(const ImuRecording& in, double rate_hz, ImuRecording& out, std::string& error) {
  // Anti-aliased: each output sample is the mean of the input samples within half an output period
  // of it (a box filter of one output period, first null at rate_hz; no delay). The reference
  // orientation is interpolated (slerp), the movement flag taken from the nearest input sample.
  out = ImuRecording{};
  out.name = in.name;
  out.path = in.path;
  out.rate_hz = rate_hz;
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    error = in.path + ": cannot resample to " + std::to_string(rate_hz) + " Hz";
    return false;
  }
  if (in.size() < 2) return true;
  const double t0 = in.t_s.front(), t1 = in.t_s.back();
  const double half = 0.5 / rate_hz;
  const double n_samples = std::floor((t1 - t0) * rate_hz) + 1;
  if (!(n_samples <= static_cast<double>(kMaxImuSamples))) {
    char b[200];
    std::snprintf(b, sizeof b,
                  ": %.6g s at %.6g Hz is %.6g samples, more than the limit of %zu samples",
                  t1 - t0, rate_hz, n_samples, kMaxImuSamples);
    error = in.path + b;
    return false;
  }
  const auto n = static_cast<std::size_t>(n_samples);
  out.t_s.reserve(n);
  std::size_t j = 0, lo = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = t0 + static_cast<double>(i) / rate_hz;
    while (j + 2 < in.size() && in.t_s[j + 1] <= t) ++j;
    while (lo + 1 < in.size() && in.t_s[lo] < t - half) ++lo;
    Eigen::Vector3d g = Eigen::Vector3d::Zero(), a = g, m = g;
    int cnt = 0;
    for (std::size_t k = lo; k < in.size() && in.t_s[k] <= t + half; ++k, ++cnt) {
      g += in.gyr_rad_s[k];
      a += in.acc_m_s2[k];
      m += in.mag_uT[k];
    }
    if (cnt == 0) {
      g = in.gyr_rad_s[j];
      a = in.acc_m_s2[j];
      m = in.mag_uT[j];
      cnt = 1;
    }
    const double u = std::clamp((t - in.t_s[j]) / (in.t_s[j + 1] - in.t_s[j]), 0.0, 1.0);
    out.t_s.push_back(t - t0);
    out.gyr_rad_s.push_back(g / cnt);
    out.acc_m_s2.push_back(a / cnt);
    out.mag_uT.push_back(m / cnt);
    if (in.has_reference()) {
      const Eigen::Vector4d& qa = in.ref_q_nav_body[j];
      const Eigen::Vector4d& qb = in.ref_q_nav_body[j + 1];
      if (qa.allFinite() && qb.allFinite()) {
        out.ref_q_nav_body.push_back(slerp(qa, qb, u));
      } else {
        const Eigen::Vector4d& near = u < 0.5 ? qa : qb;
        out.ref_q_nav_body.push_back(
            near.allFinite() ? near
                             : Eigen::Vector4d::Constant(std::numeric_limits<double>::quiet_NaN()));
      }
    }
    if (!in.movement.empty()) out.movement.push_back(in.movement[u < 0.5 ? j : j + 1]);
  }
  count_nonfinite(out);
  return true;
}

}  // namespace bracelet::hostsim
