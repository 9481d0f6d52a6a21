// Recording I/O: CSV and .mat readers, their errors, resampling; the BROAD error measure.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <tuple>

#include <matio.h>

#include "io/csv.hpp"
#include "io/imu_recording.hpp"
#include "io/json.hpp"
#include "orient/broad_error.hpp"
#include "orient/run_orientation.hpp"

namespace {

using namespace bracelet::hostsim;

std::string temp_path(const std::string& name) {
  return std::string(::testing::TempDir()) + "/" + name;
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
}

TEST(CsvRecording, ReadsSamplesAndRate) {
  const std::string p = temp_path("ok.csv");
  write_file(p,
             "t_s,gx,gy,gz,ax,ay,az,mx,my,mz\n"
             "0.00,0,0,0,0,0,9.8,0,20,-40\n"
             "0.01,0.1,0,0,0,0,9.8,0,20,-40\n"
             "0.02,0.1,0,0,0,0,9.8,nan,20,-40\n");
  ImuRecording r;
  std::string err;
  ASSERT_TRUE(load_imu_recording(p, r, err)) << err;
  EXPECT_EQ(r.size(), 3u);
  EXPECT_NEAR(r.rate_hz, 100.0, 1e-9);
  EXPECT_EQ(r.nonfinite_mag, 1u);
  EXPECT_FALSE(r.has_reference());
}

TEST(CsvRecording, ErrorsNameFileLineAndColumn) {
  ImuRecording r;
  std::string err;
  const std::string p1 = temp_path("missing.csv");
  write_file(p1, "t_s,gx,gy,gz,ax,ay,az,mx,my\n0,0,0,0,0,0,0,0,0\n");
  EXPECT_FALSE(load_imu_recording(p1, r, err));
  EXPECT_NE(err.find("missing.csv:1: missing column 'mz'"), std::string::npos) << err;

  const std::string p2 = temp_path("bad.csv");
  write_file(
      p2,
      "t_s,gx,gy,gz,ax,ay,az,mx,my,mz\n0,0,0,0,0,0,9.8,0,20,-40\n0.01,0,x1,0,0,0,9.8,0,20,-40\n");
  EXPECT_FALSE(load_imu_recording(p2, r, err));
  EXPECT_NE(err.find("bad.csv:3: column 'gy': 'x1' is not a number"), std::string::npos) << err;

  const std::string p3 = temp_path("short.csv");
  write_file(p3, "t_s,gx,gy,gz,ax,ay,az,mx,my,mz\n0,0,0,0,0,0,9.8,0,20,-40\n0.01,0,0\n");
  EXPECT_FALSE(load_imu_recording(p3, r, err));
  EXPECT_NE(err.find("short.csv:3: 3 fields"), std::string::npos) << err;

  const std::string p4 = temp_path("time.csv");
  write_file(
      p4,
      "t_s,gx,gy,gz,ax,ay,az,mx,my,mz\n0.01,0,0,0,0,0,9.8,0,20,-40\n0.01,0,0,0,0,0,9.8,0,20,-40\n");
  EXPECT_FALSE(load_imu_recording(p4, r, err));
  EXPECT_NE(err.find("time.csv:3: t_s does not increase"), std::string::npos) << err;

  EXPECT_FALSE(load_imu_recording(temp_path("nope.csv"), r, err));
  EXPECT_NE(err.find("nope.csv: cannot open"), std::string::npos) << err;
  EXPECT_FALSE(load_imu_recording(temp_path("x.txt"), r, err));
  EXPECT_NE(err.find("unknown input type"), std::string::npos) << err;
}

ImuRecording small_recording() {
  ImuRecording r;
  r.name = "small";
  r.rate_hz = 100;
  for (int i = 0; i < 50; ++i) {
    r.t_s.push_back(i * 0.01);
    r.gyr_rad_s.emplace_back(0.01 * i, 0, 0);
    r.acc_m_s2.emplace_back(0, 0, 9.81);
    r.mag_uT.emplace_back(0, 20, -40);
    r.ref_q_nav_body.emplace_back(1, 0, 0, 0);
    r.movement.push_back(i >= 10);
  }
  return r;
}

TEST(MatRecording, RoundTripsThroughWriteAndRead) {
  const ImuRecording w = small_recording();
  const std::string p = temp_path("rt.mat");
  std::string err;
  ASSERT_TRUE(write_broad_mat(p, w, err)) << err;
  ImuRecording r;
  ASSERT_TRUE(load_imu_recording(p, r, err)) << err;
  ASSERT_EQ(r.size(), w.size());
  EXPECT_EQ(r.rate_hz, 100.0);
  EXPECT_EQ(r.gyr_rad_s[20], w.gyr_rad_s[20]);
  EXPECT_EQ(r.movement, w.movement);
  EXPECT_EQ(r.name, "rt");
}

// Writes a .mat with the given double fields (name, rows, cols), all zeros but sampling_rate.
void write_mat(const std::string& path,
               const std::vector<std::tuple<const char*, size_t, size_t>>& f) {
  mat_t* m = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(m, nullptr);
  for (const auto& [name, rows, cols] : f) {
    std::vector<double> data(rows * cols, std::string(name) == "sampling_rate" ? 100.0 : 0.0);
    size_t dims[2] = {rows, cols};
    matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data.data(), 0);
    Mat_VarWrite(m, v, MAT_COMPRESSION_NONE);
    Mat_VarFree(v);
  }
  Mat_Close(m);
}

TEST(MatRecording, MissingFieldAndWrongShapeAreNamed) {
  ImuRecording r;
  std::string err;
  const std::string p1 = temp_path("noacc.mat");
  write_mat(p1, {{"imu_gyr", 10, 3}, {"imu_mag", 10, 3}, {"sampling_rate", 1, 1}});
  EXPECT_FALSE(load_imu_recording(p1, r, err));
  EXPECT_NE(err.find("noacc.mat: missing field 'imu_acc'"), std::string::npos) << err;

  const std::string p2 = temp_path("shape.mat");
  write_mat(p2,
            {{"imu_gyr", 10, 3}, {"imu_acc", 10, 2}, {"imu_mag", 10, 3}, {"sampling_rate", 1, 1}});
  EXPECT_FALSE(load_imu_recording(p2, r, err));
  EXPECT_NE(err.find("shape.mat: field 'imu_acc' has shape 10 x 2, expected 10 x 3"),
            std::string::npos)
      << err;

  const std::string p3 = temp_path("quat.mat");
  write_mat(p3, {{"imu_gyr", 10, 3},
                 {"imu_acc", 10, 3},
                 {"imu_mag", 10, 3},
                 {"sampling_rate", 1, 1},
                 {"opt_quat", 9, 4}});
  EXPECT_FALSE(load_imu_recording(p3, r, err));
  EXPECT_NE(err.find("field 'opt_quat' has shape 9 x 4, expected 10 x 4"), std::string::npos)
      << err;

  EXPECT_FALSE(load_imu_recording(temp_path("absent.mat"), r, err));
  EXPECT_NE(err.find("absent.mat: cannot open"), std::string::npos) << err;
  const std::string bogus = temp_path("bogus.mat");
  write_file(bogus, "this is not a MATLAB file");
  EXPECT_FALSE(load_imu_recording(bogus, r, err));
  EXPECT_NE(err.find("bogus.mat"), std::string::npos) << err;
}

// A BROAD-shaped .mat whose `field` is written by `make` (the other fields good, 8 samples).
template <typename Make>
void write_mat_with(const std::string& path, const char* field, Make make) {
  mat_t* m = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(m, nullptr);
  for (const char* name : {"imu_gyr", "imu_acc", "imu_mag", "sampling_rate"}) {
    matvar_t* v = nullptr;
    if (std::string(name) == field) {
      v = make();
    } else {
      const bool rate = std::string(name) == "sampling_rate";
      std::vector<double> data(rate ? 1 : 24, rate ? 100.0 : 0.5);
      size_t dims[2] = {rate ? 1u : 8u, rate ? 1u : 3u};
      v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data.data(), 0);
    }
    ASSERT_NE(v, nullptr) << name;
    ASSERT_EQ(Mat_VarWrite(m, v, MAT_COMPRESSION_NONE), 0) << name;
    if (v->class_type == MAT_C_SPARSE) v->data = nullptr;  // the sparse parts are the caller's
    Mat_VarFree(v);
  }
  Mat_Close(m);
}

// matio hands back whatever class the file declares; reading a sparse matrix's bookkeeping as
// doubles read past its end (a SIGSEGV on a 616-byte file). Every class but a real numeric matrix
// is refused by name, before its data is read.
TEST(MatRecording, EveryClassButARealNumericMatrixIsRefusedByName) {
  size_t dims[2] = {8, 3};
  static mat_uint32_t ir[1] = {0}, jc[4] = {0, 1, 1, 1};
  static double one[1] = {1.0};
  static mat_sparse_t sparse{1, ir, 1, jc, 4, 1, one};
  std::vector<double> re(24, 1.0), im(24, 2.0);
  mat_complex_split_t z{re.data(), im.data()};
  std::vector<char> chars(24, 'a');
  std::vector<long long> i64(24, 5);
  std::vector<double> d3(48, 0.5);
  size_t dims3[3] = {8, 3, 2};
  const std::pair<std::function<matvar_t*()>, std::string> cases[] = {
      {[&] {
         return Mat_VarCreate("imu_gyr", MAT_C_SPARSE, MAT_T_DOUBLE, 2, dims, &sparse,
                              MAT_F_DONT_COPY_DATA);
       },
       "field 'imu_gyr' is a sparse matrix, expected a real numeric matrix"},
      {[&] {
         return Mat_VarCreate("imu_gyr", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &z, MAT_F_COMPLEX);
       },
       "field 'imu_gyr' is complex, expected a real numeric matrix"},
      {[&] { return Mat_VarCreate("imu_gyr", MAT_C_CHAR, MAT_T_UINT8, 2, dims, chars.data(), 0); },
       "field 'imu_gyr' is a char array"},
      {[&] { return Mat_VarCreate("imu_gyr", MAT_C_INT64, MAT_T_INT64, 2, dims, i64.data(), 0); },
       "field 'imu_gyr' is a 64-bit integer matrix"},
      {[&] { return Mat_VarCreate("imu_gyr", MAT_C_DOUBLE, MAT_T_DOUBLE, 3, dims3, d3.data(), 0); },
       "field 'imu_gyr' has 3 dimensions, expected a matrix"},
      {[&] {
         const char* names[1] = {"x"};
         size_t d1[2] = {1, 1};
         return Mat_VarCreateStruct("imu_gyr", 2, d1, names, 1);
       },
       "field 'imu_gyr' is a struct"},
      {[&] {
         size_t d1[2] = {1, 1};
         return Mat_VarCreate("sampling_rate", MAT_C_SPARSE, MAT_T_DOUBLE, 2, d1, &sparse,
                              MAT_F_DONT_COPY_DATA);
       },
       "field 'sampling_rate' is a sparse matrix"},
  };
  for (const auto& [make, want] : cases) {
    const std::string p = temp_path("class.mat");
    const std::string field = want.substr(7, want.find('\'', 7) - 7);
    write_mat_with(p, field.c_str(), make);
    ImuRecording r;
    std::string err;
    EXPECT_FALSE(load_imu_recording(p, r, err)) << want;
    EXPECT_NE(err.find("class.mat: " + want), std::string::npos) << err;
  }
  // Logical and integer matrices are numbers (a movement mask is often logical).
  std::vector<std::uint8_t> ones(24, 1);
  const std::string p = temp_path("logical.mat");
  write_mat_with(p, "imu_gyr", [&] {
    return Mat_VarCreate("imu_gyr", MAT_C_UINT8, MAT_T_UINT8, 2, dims, ones.data(), MAT_F_LOGICAL);
  });
  ImuRecording r;
  std::string err;
  ASSERT_TRUE(load_imu_recording(p, r, err)) << err;
  EXPECT_EQ(r.gyr_rad_s[7], Eigen::Vector3d(1, 1, 1));
}

// A small good .mat (10 samples) as bytes, for tests that damage it.
std::string small_mat_bytes(const std::string& path) {
  write_mat(path,
            {{"imu_gyr", 10, 3}, {"imu_acc", 10, 3}, {"imu_mag", 10, 3}, {"sampling_rate", 1, 1}});
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f << bytes;
}

TEST(MatRecording, AFieldClaimingMoreDataThanTheFileCanHoldIsRefusedBeforeReading) {
  // A header that says 9961472 x 3 doubles in a file of about a kilobyte.
  const std::string p = temp_path("claims.mat");
  std::string bytes = small_mat_bytes(p);
  // The first array's dimensions: the int32 pair 10, 3 (little endian).
  const std::string dims("\x0a\x00\x00\x00\x03\x00\x00\x00", 8);
  const auto at = bytes.find(dims);
  ASSERT_NE(at, std::string::npos);
  bytes.replace(at, 4, std::string("\x00\x00\x98\x00", 4));  // 9961472 rows
  write_bytes(p, bytes);
  ImuRecording r;
  std::string err;
  EXPECT_FALSE(load_imu_recording(p, r, err));
  EXPECT_NE(err.find("claims.mat: field 'imu_gyr' claims 29884416 elements, more than a"),
            std::string::npos)
      << err;
}

// libmatio sizes its allocations from the file's tags: each tag must fit in what holds it. A name
// length flipped to 2^29 in a 600-byte file once cost 2.6 s and half a gigabyte inside matio.
TEST(MatRecording, ATagThatRunsPastItsArrayIsRefusedBeforeMatioReadsIt) {
  const std::string p = temp_path("tag.mat");
  std::string bytes = small_mat_bytes(p);
  // The first array's name sub-element: miINT8 (1), length 7, "imu_gyr".
  const std::string name("\x01\x00\x00\x00\x07\x00\x00\x00imu_gyr", 15);
  const auto at = bytes.find(name);
  ASSERT_NE(at, std::string::npos);
  bytes[at + 7] = 0x20;  // length 0x20000007
  write_bytes(p, bytes);
  ImuRecording r;
  std::string err;
  EXPECT_FALSE(load_imu_recording(p, r, err));
  EXPECT_NE(err.find("tag.mat: not a readable MATLAB 5 file (the element at byte 128: a tag "
                     "inside an array runs past it)"),
            std::string::npos)
      << err;
  // The name restored but the file cut short: the last element runs past the end.
  bytes[at + 7] = 0x00;
  bytes.resize(bytes.size() - 4);
  write_bytes(p, bytes);
  EXPECT_FALSE(load_imu_recording(p, r, err));
  EXPECT_NE(err.find("runs past the end of the file"), std::string::npos) << err;
}

TEST(Resample, ASampleCountBeyondTheLimitIsAnError) {
  // Three rows, the last 10^9 s later: at 100 Hz that is 10^11 samples.
  const std::string p = temp_path("gap.csv");
  write_file(p,
             "t_s,gx,gy,gz,ax,ay,az,mx,my,mz\n0,0,0,0,0,0,9.8,20,0,-40\n"
             "0.01,0,0,0,0,0,9.8,20,0,-40\n1000000000,0,0,0,0,0,9.8,20,0,-40\n");
  ImuRecording raw, out;
  std::string err;
  ASSERT_TRUE(load_imu_recording(p, raw, err)) << err;
  EXPECT_FALSE(resample(raw, 100.0, out, err));
  EXPECT_NE(err.find("gap.csv: 1e+09 s at 100 Hz is 1e+11 samples, more than the limit of "
                     "10000000 samples"),
            std::string::npos)
      << err;
  EXPECT_FALSE(resample(raw, 0.0, out, err));
  EXPECT_FALSE(resample(raw, std::nan(""), out, err));
}

TEST(Resample, KeepsConstantSignalsAndLength) {
  ImuRecording in;
  in.rate_hz = 285.714;
  for (int i = 0; i < 2858; ++i) {
    in.t_s.push_back(i / in.rate_hz);
    in.gyr_rad_s.emplace_back(0.5, -0.25, 0.125);
    in.acc_m_s2.emplace_back(0, 0, 9.81);
    in.mag_uT.emplace_back(0, 20, -40);
  }
  ImuRecording out;
  std::string err;
  ASSERT_TRUE(resample(in, 100.0, out, err)) << err;
  EXPECT_EQ(out.rate_hz, 100.0);
  EXPECT_EQ(out.size(), 1000u);
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_NEAR((out.gyr_rad_s[i] - Eigen::Vector3d(0.5, -0.25, 0.125)).norm(), 0.0, 1e-12);
    EXPECT_NEAR(out.t_s[i], static_cast<double>(i) * 0.01, 1e-12);
  }
}

TEST(BroadError, SplitsHeadingAndInclination) {
  // Estimate rotated from the reference by 10 deg about the earth z axis: pure heading error.
  const double a = 10 * M_PI / 180;
  const Eigen::Vector4d ref(1, 0, 0, 0);
  const Eigen::Vector4d yaw(std::cos(a / 2), 0, 0, std::sin(a / 2));
  const Eigen::Vector4d tilt(std::cos(a / 2), std::sin(a / 2), 0, 0);
  double t, h, i;
  orientation_error_rad(yaw, ref, t, h, i);
  EXPECT_NEAR(t, a, 1e-12);
  EXPECT_NEAR(h, a, 1e-12);
  EXPECT_NEAR(i, 0, 1e-7);
  orientation_error_rad(tilt, ref, t, h, i);
  EXPECT_NEAR(t, a, 1e-12);
  EXPECT_NEAR(h, 0, 1e-12);
  EXPECT_NEAR(i, a, 1e-12);
  orientation_error_rad(-yaw, ref, t, h, i);  // sign of a quaternion does not matter
  EXPECT_NEAR(t, a, 1e-12);
}

TEST(BroadError, RmseUsesMovementAndSkipsNanReference) {
  ImuRecording r = small_recording();
  r.ref_q_nav_body[15] = Eigen::Vector4d::Constant(NAN);
  const double a = 2 * M_PI / 180;
  std::vector<Eigen::Vector4d> est(r.size(),
                                   Eigen::Vector4d(std::cos(a / 2), 0, 0, std::sin(a / 2)));
  for (int k = 0; k < 10; ++k) est[k] = Eigen::Vector4d(0, 1, 0, 0);  // not in motion: ignored
  const OrientationError e = broad_rmse(est, r);
  EXPECT_EQ(e.samples, 39u);
  EXPECT_NEAR(e.total_deg, 2.0, 1e-9);
}

TEST(RunOrientation, InitialisesFromFirstUsableSampleAndSkipsNonFinite) {
  ImuRecording r = small_recording();
  r.acc_m_s2[0] = Eigen::Vector3d::Zero();  // unusable: initialisation moves to sample 1
  r.gyr_rad_s[5] = Eigen::Vector3d(NAN, 0, 0);
  for (ScalarKind s : {ScalarKind::kDouble, ScalarKind::kFloat, ScalarKind::kFixed}) {
    OrientOptions o;
    o.scalar = s;
    const OrientResult res = run_orientation(r, o);
    ASSERT_TRUE(res.initialised);
    EXPECT_EQ(res.init_sample, 1u);
    EXPECT_EQ(res.skipped_gyr, 1u) << to_string(s);
    for (const auto& q : res.q_nav_body) EXPECT_TRUE(q.allFinite());
  }
}

TEST(Json, ParsesAndReportsLineAndColumn) {
  Json j;
  std::string err;
  ASSERT_TRUE(Json::parse(R"({"a": [1, 2.5, "x"], "b": {"c": true, "d": null}})", "t", j, err))
      << err;
  EXPECT_EQ(j.find("a")->items().size(), 3u);
  EXPECT_EQ(j.find("a")->items()[1].as_number(), 2.5);
  EXPECT_TRUE(j.find("b")->find("c")->as_bool());
  EXPECT_FALSE(Json::parse("{\n  \"a\": [1,\n  2,,]\n}", "f.json", j, err));
  EXPECT_EQ(err.rfind("f.json:3:5:", 0), 0u) << err;
  Json o = Json::object();
  o.set("k", Json::number(1.5));
  o.set("s", Json::string("a\"b"));
  EXPECT_EQ(o.dump(), R"({"k":1.5,"s":"a\"b"})");
}

TEST(Json, NumbersAreRfc8259Only) {
  Json j;
  std::string err;
  const std::pair<const char*, double> good[] = {{"0", 0.0},      {"-0.5", -0.5}, {"12e-1", 1.2},
                                                 {"1E+2", 100.0}, {"0.25", 0.25}, {"-7", -7.0}};
  for (const auto& [text, want] : good) {
    ASSERT_TRUE(Json::parse(std::string("[") + text + "]", "n.json", j, err))
        << text << ": " << err;
    EXPECT_EQ(j.items()[0].as_number(), want) << text;
  }
  // strtod took all of these (hex as its value, 00.25 as 0.25, NaN and Infinity as such).
  for (const char* bad : {"0x10", "0x0.4p0", "00.25", "01", "+1", ".25", "1.", "1e", "1.5.2", "NaN",
                          "Infinity", "-Infinity", "1e400", "- 1", "0.25e+"}) {
    EXPECT_FALSE(Json::parse(std::string("{\"k\": ") + bad + "}", "n.json", j, err)) << bad;
    EXPECT_EQ(err.rfind("n.json:1:7: ", 0), 0u) << bad << ": " << err;
  }
  EXPECT_FALSE(Json::parse("[0x10]", "n.json", j, err));
  EXPECT_EQ(err,
            "n.json:1:2: '0x10' is not a JSON number (decimal, no leading zeros, hex, '+' or "
            "words)");
  EXPECT_FALSE(Json::parse("[1e400]", "n.json", j, err));
  EXPECT_EQ(err, "n.json:1:2: number '1e400' is out of range");
}

TEST(Json, StringsTakeOnlyTheStandardEscapes) {
  Json j;
  std::string err;
  ASSERT_TRUE(Json::parse(R"(["a\"b\\c\/d\n\u0041\u00e9"])", "s.json", j, err)) << err;
  EXPECT_EQ(j.items()[0].as_string(), "a\"b\\c/d\nA\xc3\xa9");
  EXPECT_FALSE(Json::parse(R"(["\q"])", "s.json", j, err));
  EXPECT_NE(err.find("bad escape \\q"), std::string::npos) << err;
  EXPECT_FALSE(Json::parse(R"(["\u12g4"])", "s.json", j, err));
  EXPECT_NE(err.find("bad \\u escape"), std::string::npos) << err;
  EXPECT_FALSE(Json::parse("[\"a\tb\"]", "s.json", j, err));
  EXPECT_NE(err.find("control character in a string"), std::string::npos) << err;
}

TEST(CsvRecording, NumbersAreStrictDecimal) {
  ImuRecording r;
  std::string err;
  for (const char* bad : {"0x1p-6", "0x10", "inf", "-infinity", "1e999", "1.5abc", "--1"}) {
    const std::string p = temp_path("strict.csv");
    write_file(p, std::string("t_s,gx,gy,gz,ax,ay,az,mx,my,mz\n0,0,0,0,0,0,9.8,0,20,-40\n0.01,") +
                      bad + ",0,0,0,0,9.8,0,20,-40\n");
    EXPECT_FALSE(load_imu_recording(p, r, err)) << bad;
    EXPECT_NE(err.find("strict.csv:3: column 'gx': '" + std::string(bad) + "' is not a number"),
              std::string::npos)
        << err;
  }
}

TEST(CsvRecording, ALineLongerThanTheLimitIsAnError) {
  const std::string p = temp_path("long.csv");
  write_file(p, "t_s,gx,gy,gz,ax,ay,az,mx,my,mz\n0,0,0,0,0,0,9.8,0,20,-40\n" +
                    std::string(kMaxCsvLineBytes + 1, '1') + "\n");
  ImuRecording r;
  std::string err;
  EXPECT_FALSE(load_imu_recording(p, r, err));
  EXPECT_NE(err.find("long.csv:3: line longer than 65536 bytes"), std::string::npos) << err;
}

}  // namespace
