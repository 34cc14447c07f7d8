#include "io/formats/pcd.h"

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "tests/io/formats/format_test_util.h"

namespace roomex::io {
namespace {
namespace fs = std::filesystem;

std::string WriteBytes(const std::string& name, const std::string& bytes) {
  return test::TempFile("roomex_pcd_test", name, bytes);
}
std::string TempPath(const std::string& name) { return WriteBytes(name, ""); }

std::string Raw(const void* p, std::size_t n) { return std::string(static_cast<const char*>(p), n); }

Cloud RandomCloud(int n, unsigned seed) { return test::RandomCloud(n, seed, 20.0f); }

Eigen::Isometry3d SomePose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.rotate(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.3, 1.0).normalized()));
  T.translation() = Eigen::Vector3d(12.345678901, -3.25, 1.1);
  return T;
}

// The FormatError message of reading `path`, or "(no error)".
std::string ErrorOf(const std::string& path) {
  return test::ErrorOf([&] { ReadPcd(path); });
}

std::string XyzHeader(const std::string& width, const std::string& height, const std::string& data,
                      const std::string& points = "") {
  return "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " +
         width + "\nHEIGHT " + height + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         (points.empty() ? width : points) + "\nDATA " + data + "\n";
}

using test::ExpectContains;
using test::ExpectSameCloud;

TEST(PcdTest, RoundTripsAsciiBinaryAndCompressedExactly) {
  const Cloud cloud = RandomCloud(5000, 7);
  const Eigen::Isometry3d T = SomePose();
  for (PcdDataFormat f : {PcdDataFormat::kAscii, PcdDataFormat::kBinary,
                          PcdDataFormat::kBinaryCompressed}) {
    SCOPED_TRACE(ToString(f));
    const std::string path = TempPath(std::string("round_trip_") + ToString(f) + ".pcd");
    WritePcd(path, cloud, T, f);
    const PcdScan back = ReadPcd(path);
    EXPECT_EQ(back.format, f);
    EXPECT_TRUE(back.has_viewpoint);
    EXPECT_EQ(back.points_in_file, 5000u);
    EXPECT_EQ(back.dropped_nonfinite, 0u);
    ExpectSameCloud(*back.points_sensor, cloud);
    EXPECT_TRUE(back.T_world_sensor.isApprox(T, 1e-12));
  }
}

TEST(PcdTest, CompressedFileOfRepetitiveDataIsSmallAndExact) {
  Cloud cloud;
  for (int i = 0; i < 20000; ++i) cloud.push_back(pcl::PointXYZ(1.0f, static_cast<float>(i % 7), 2.5f));
  const std::string path = TempPath("repetitive.pcd");
  WritePcd(path, cloud, Eigen::Isometry3d::Identity(), PcdDataFormat::kBinaryCompressed);
  EXPECT_LT(fs::file_size(path), 20000u * 12 / 10);  // LZF found the repeats
  ExpectSameCloud(*ReadPcd(path).points_sensor, cloud);
}

TEST(PcdTest, ReadsWhatPclWritesInAllThreeFormats) {
  Cloud cloud = RandomCloud(3000, 11);
  cloud.sensor_origin_ = Eigen::Vector4f(1.5f, -2.0f, 0.5f, 0.0f);
  cloud.sensor_orientation_ = Eigen::Quaternionf(Eigen::AngleAxisf(0.4f, Eigen::Vector3f::UnitZ()));
  const std::string a = TempPath("pcl_ascii.pcd"), b = TempPath("pcl_binary.pcd"),
                    c = TempPath("pcl_compressed.pcd");
  ASSERT_EQ(pcl::io::savePCDFileASCII(a, cloud), 0);
  ASSERT_EQ(pcl::io::savePCDFileBinary(b, cloud), 0);
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(c, cloud), 0);
  ExpectSameCloud(*ReadPcd(b).points_sensor, cloud);
  ExpectSameCloud(*ReadPcd(c).points_sensor, cloud);
  const PcdScan ascii = ReadPcd(a);  // PCL writes ascii with 8 significant digits
  ASSERT_EQ(ascii.points_sensor->size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    EXPECT_NEAR((*ascii.points_sensor)[i].x, cloud[i].x, 1e-5);
  const PcdScan s = ReadPcd(c);
  EXPECT_NEAR(s.T_world_sensor.translation().x(), 1.5, 1e-6);
  EXPECT_NEAR(s.T_world_sensor.translation().y(), -2.0, 1e-6);
  EXPECT_NEAR(Eigen::AngleAxisd(s.T_world_sensor.rotation()).angle(), 0.4, 1e-6);
}

TEST(PcdTest, ReadsExtraFieldsAndPaddingFromPcl) {
  pcl::PointCloud<pcl::PointXYZRGBNormal> cloud;  // padded point type with extra fields
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  for (int i = 0; i < 500; ++i) {
    pcl::PointXYZRGBNormal p;
    p.x = u(rng);
    p.y = u(rng);
    p.z = u(rng);
    p.r = 10;
    p.normal_x = 1.0f;
    p.curvature = 0.5f;
    cloud.push_back(p);
  }
  const std::string b = TempPath("pcl_rgbn_binary.pcd"), c = TempPath("pcl_rgbn_compressed.pcd");
  ASSERT_EQ(pcl::io::savePCDFileBinary(b, cloud), 0);
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(c, cloud), 0);
  for (const std::string& path : {b, c}) {
    const PcdScan s = ReadPcd(path);
    ASSERT_EQ(s.points_sensor->size(), cloud.size()) << path;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      EXPECT_EQ((*s.points_sensor)[i].x, cloud[i].x);
      EXPECT_EQ((*s.points_sensor)[i].z, cloud[i].z);
    }
  }
}

TEST(PcdTest, PclReadsTheCompressedFilesWeWrite) {
  const Cloud cloud = RandomCloud(4000, 5);
  const std::string path = TempPath("ours_compressed.pcd");
  WritePcd(path, cloud, SomePose(), PcdDataFormat::kBinaryCompressed);
  Cloud back;
  ASSERT_EQ(pcl::io::loadPCDFile(path, back), 0);  // a trusted file: ours
  ExpectSameCloud(back, cloud);
  EXPECT_NEAR(back.sensor_origin_.x(), SomePose().translation().x(), 1e-5);
}

TEST(PcdTest, LzfRoundTripsAndRefusesCorruptStreams) {
  std::mt19937 rng(9);
  std::vector<std::uint8_t> data(100000);
  for (std::size_t i = 0; i < data.size(); ++i)
    data[i] = i % 3000 < 1500 ? static_cast<std::uint8_t>(rng() % 4) : static_cast<std::uint8_t>(rng());
  const std::vector<std::uint8_t> z = LzfCompress(data.data(), data.size());
  EXPECT_LT(z.size(), data.size());
  std::vector<std::uint8_t> out(data.size());
  std::size_t n = 0;
  ASSERT_EQ(LzfDecompress(z.data(), z.size(), out.data(), out.size(), &n), LzfStatus::kOk);
  EXPECT_EQ(n, data.size());
  EXPECT_EQ(out, data);
  // Too small an output, a cut-off stream, a back-reference before the start.
  EXPECT_EQ(LzfDecompress(z.data(), z.size(), out.data(), out.size() - 1, &n), LzfStatus::kOutputFull);
  const std::uint8_t cut[] = {5, 'a', 'b'};
  EXPECT_EQ(LzfDecompress(cut, sizeof(cut), out.data(), out.size(), &n), LzfStatus::kTruncatedInput);
  const std::uint8_t back[] = {0, 'a', 0x20, 0x05};  // copy 3 bytes from 6 back after 1 byte
  EXPECT_EQ(LzfDecompress(back, sizeof(back), out.data(), out.size(), &n), LzfStatus::kBadBackReference);
}

// ---- bad input: each a specific error naming the file and the field ----

TEST(PcdBadInputTest, ZeroByteFile) {
  const std::string p = WriteBytes("zero.pcd", "");
  EXPECT_EQ(ErrorOf(p), p + ": empty file (0 bytes), not a PCD");
}

TEST(PcdBadInputTest, TruncatedBinaryBody) {
  const float xyz[9] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  const std::string p = WriteBytes("truncated.pcd", XyzHeader("3", "1", "binary") + Raw(xyz, 30));
  const std::string e = ErrorOf(p);
  ExpectContains(e, p + ": header field POINTS = 3 needs 36 bytes of binary data");
  ExpectContains(e, "but 30 follow the header (truncated)");
}

TEST(PcdBadInputTest, TruncatedAsciiBody) {
  const std::string p = WriteBytes("truncated_ascii.pcd", XyzHeader("4", "1", "ascii") +
                                                            "1.5 2.5 3.5\n4.5 5.5 6.5\n7.5 8.5 9.5\n");
  EXPECT_EQ(ErrorOf(p), p + ": body ends after 3 of POINTS = 4 points (truncated)");
}

TEST(PcdBadInputTest, DataWithoutFormat) {
  const std::string p = WriteBytes("no_format.pcd", XyzHeader("1", "1", ""));
  EXPECT_EQ(ErrorOf(p), p + ": header field DATA has no format (ascii, binary or binary_compressed)");
}

TEST(PcdBadInputTest, PointsFarLargerThanTheFile) {
  for (const char* data : {"binary", "ascii"}) {
    const std::string p =
        WriteBytes(std::string("huge_points_") + data + ".pcd",
                   XyzHeader("1000000000", "1", data) + "1 2 3\n");
    const std::string e = ErrorOf(p);
    ExpectContains(e, p + ": header field POINTS = 1000000000 ");
    ExpectContains(e, "(truncated)");
  }
}

TEST(PcdBadInputTest, PointsDisagreeingWithWidthTimesHeight) {
  const std::string p = WriteBytes("points_mismatch.pcd", XyzHeader("2", "1", "ascii", "5"));
  EXPECT_EQ(ErrorOf(p), p + ": header field POINTS = 5 does not match WIDTH*HEIGHT = 2");
}

TEST(PcdBadInputTest, WidthTimesHeightOverflows32Bits) {
  const std::string p = WriteBytes("scan_000003.pcd", XyzHeader("2147483648", "4", "binary", "8589934592"));
  EXPECT_EQ(ErrorOf(p), p + ": header field WIDTH*HEIGHT = 8589934592 overflows 32 bits");
  const std::string q = WriteBytes("width_overflow.pcd", XyzHeader("4294967296", "1", "binary"));
  EXPECT_EQ(ErrorOf(q), q + ": header field WIDTH value '4294967296' overflows 32 bits");
}

TEST(PcdBadInputTest, CountOverflows32Bits) {
  const std::string head =
      "VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 ";
  const std::string tail = "\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n" + std::string(64, '\0');
  const std::string p = WriteBytes("count_overflow.pcd", head + "4294967296" + tail);
  EXPECT_EQ(ErrorOf(p), p + ": header field COUNT value '4294967296' of field 'rgb' overflows 32 bits");
  const std::string q = WriteBytes("count_point_size.pcd", head + "2000000000" + tail);
  EXPECT_EQ(ErrorOf(q), q + ": header fields SIZE*COUNT: one point takes 8000000012 bytes, which "
                            "overflows 32 bits");
}

TEST(PcdBadInputTest, CompressedBodyWhoseStoredSizeIsTooSmall) {
  const Cloud cloud = RandomCloud(10, 1);
  const std::string good = TempPath("compressed_good.pcd");
  WritePcd(good, cloud, Eigen::Isometry3d::Identity(), PcdDataFormat::kBinaryCompressed);
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t body = bytes.find("DATA binary_compressed\n") + 23;
  // The stored uncompressed size says 96 bytes where 10 points need 120: upstream PCL
  // resizes its buffer to 96 and then writes 120.
  std::string small = bytes;
  const std::uint32_t ninety_six = 96;
  std::memcpy(&small[body + 4], &ninety_six, 4);
  const std::string p = WriteBytes("compressed_small.pcd", small);
  EXPECT_EQ(ErrorOf(p), p + ": binary_compressed stored uncompressed size 96 is too small: header "
                            "field POINTS = 10 need 120 bytes");
  // The stored compressed size is larger than what the file holds.
  std::string cut = bytes.substr(0, bytes.size() - 5);
  const std::string q = WriteBytes("compressed_cut.pcd", cut);
  ExpectContains(ErrorOf(q), q + ": binary_compressed stored compressed size ");
  ExpectContains(ErrorOf(q), "(truncated)");
  // A stored compressed size too small for LZF to expand to the uncompressed size.
  std::string tiny = bytes;
  const std::uint32_t one = 1;
  std::memcpy(&tiny[body], &one, 4);
  const std::string r = WriteBytes("compressed_tiny.pcd", tiny);
  EXPECT_EQ(ErrorOf(r), r + ": binary_compressed stored compressed size 1 is too small: LZF cannot "
                            "expand it to 120 bytes");
  // A body shorter than its 8-byte size prefix.
  const std::string s = WriteBytes("compressed_prefix.pcd", XyzHeader("1", "1", "binary_compressed") + "abc");
  EXPECT_EQ(ErrorOf(s), s + ": binary_compressed body has 3 bytes, less than its 8-byte size "
                            "prefix (truncated)");
  // LZF data that does not decompress to the stated size.
  std::string corrupt = bytes;
  corrupt[body + 8] = static_cast<char>(0xE0);  // a back-reference before the start
  const std::string t = WriteBytes("compressed_corrupt.pcd", corrupt);
  ExpectContains(ErrorOf(t), t + ": binary_compressed LZF data has a back-reference before its start");
}

TEST(PcdBadInputTest, NegativeOrMismatchedSizeAndType) {
  auto header = [](const std::string& size, const std::string& type) {
    return "FIELDS x y z\nSIZE " + size + "\nTYPE " + type + "\nWIDTH 0\nDATA ascii\n";
  };
  const std::string a = WriteBytes("size_negative.pcd", header("4 -4 4", "F F F"));
  EXPECT_EQ(ErrorOf(a), a + ": header field SIZE value '-4' of field 'y' is negative");
  const std::string b = WriteBytes("size_type.pcd", header("4 4 2", "F F F"));
  EXPECT_EQ(ErrorOf(b), b + ": header fields TYPE F and SIZE 2 of field 'z' do not match (F: 4 or 8; "
                            "I, U: 1, 2, 4 or 8)");
  const std::string c = WriteBytes("size_count.pcd", header("4 4", "F F F"));
  EXPECT_EQ(ErrorOf(c), c + ": header field SIZE has 2 values for 3 FIELDS");
  const std::string d = WriteBytes("type_bad.pcd", header("4 4 4", "F Q F"));
  EXPECT_EQ(ErrorOf(d), d + ": header field TYPE value 'Q' of field 'y' is not F, I or U");
  const std::string e = WriteBytes("size_word.pcd", header("4 four 4", "F F F"));
  EXPECT_EQ(ErrorOf(e), e + ": header field SIZE value 'four' of field 'y' is not an integer");
}

TEST(PcdBadInputTest, OtherHeaderMistakes) {
  const std::string a = WriteBytes("no_x.pcd", "FIELDS a y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nDATA ascii\n");
  EXPECT_EQ(ErrorOf(a), a + ": header field FIELDS has no x");
  const std::string b = WriteBytes("unknown_kw.pcd", "FIELDS x y z\nSIZES 4 4 4\n");
  EXPECT_EQ(ErrorOf(b), b + ": header line 2: unknown keyword 'SIZES'");
  const std::string c = WriteBytes("twice.pcd", "FIELDS x y z\nFIELDS x y z\n");
  EXPECT_EQ(ErrorOf(c), c + ": header field FIELDS appears twice (lines 1 and 2)");
  const std::string d = WriteBytes("no_data.pcd", "FIELDS x y z\nSIZE 4 4 4\n");
  EXPECT_EQ(ErrorOf(d), d + ": header ends without a DATA line");
  const std::string e = WriteBytes("bad_vp.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\n"
                                                 "VIEWPOINT 0 0 0 0 0 0 0\nDATA ascii\n");
  EXPECT_EQ(ErrorOf(e), e + ": header field VIEWPOINT: quaternion (qw qx qy qz) has norm 0, not 1");
  const std::string f = WriteBytes("binary_junk.pcd", std::string("\x89PNG\r\n\x1a\n\0\0", 10));
  ExpectContains(ErrorOf(f), f + ": header line 1: unknown keyword '?PNG'");
}

TEST(PcdBadInputTest, NonNumericAsciiValue) {
  const std::string p = WriteBytes("non_numeric.pcd", XyzHeader("2", "1", "ascii") + "1 2 3\n4 abc 6\n");
  EXPECT_EQ(ErrorOf(p), p + ": line 13: value 'abc' of field y is not a number");
  const std::string q = WriteBytes("short_line.pcd", XyzHeader("2", "1", "ascii") + "1 2 3\n40 50\n");
  EXPECT_EQ(ErrorOf(q), q + ": line 13: 2 values, a point has 3");
  const std::string r = WriteBytes("long_body.pcd", XyzHeader("1", "1", "ascii") + "1 2 3\n4 5 6\n");
  EXPECT_EQ(ErrorOf(r), r + ": line 13: more points than POINTS = 1");
}

TEST(PcdBadInputTest, NanAndInfinitePointsAreDroppedAndCounted) {
  const std::string a = WriteBytes("nan_ascii.pcd", XyzHeader("4", "1", "ascii") +
                                                      "1 2 3\nnan nan nan\n4 inf 6\n-7 8 -9\n");
  const PcdScan s = ReadPcd(a);
  EXPECT_EQ(s.points_in_file, 4u);
  EXPECT_EQ(s.dropped_nonfinite, 2u);
  ASSERT_EQ(s.points_sensor->size(), 2u);
  EXPECT_EQ((*s.points_sensor)[1].x, -7.0f);
  Cloud cloud = RandomCloud(6, 2);
  cloud[1].x = std::numeric_limits<float>::quiet_NaN();
  cloud[4].z = -std::numeric_limits<float>::infinity();
  for (PcdDataFormat f : {PcdDataFormat::kBinary, PcdDataFormat::kBinaryCompressed}) {
    const std::string path = TempPath(std::string("nan_") + ToString(f) + ".pcd");
    WritePcd(path, cloud, Eigen::Isometry3d::Identity(), f);
    const PcdScan b = ReadPcd(path);
    EXPECT_EQ(b.dropped_nonfinite, 2u) << ToString(f);
    EXPECT_EQ(b.points_sensor->size(), 4u) << ToString(f);
    EXPECT_TRUE(b.points_sensor->is_dense);
  }
}

TEST(PcdTest, EmptyScanIsAValidEmptyCloud) {
  for (PcdDataFormat f : {PcdDataFormat::kAscii, PcdDataFormat::kBinary,
                          PcdDataFormat::kBinaryCompressed}) {
    const std::string path = TempPath(std::string("empty_") + ToString(f) + ".pcd");
    WritePcd(path, Cloud(), SomePose(), f);
    const PcdScan s = ReadPcd(path);
    EXPECT_TRUE(s.points_sensor->empty()) << ToString(f);
    EXPECT_TRUE(s.T_world_sensor.isApprox(SomePose(), 1e-12));
  }
  // The hand-written header of an empty scan in a run folder, with no body at all, and one
  // whose DATA line has no newline.
  const std::string a = WriteBytes("empty_header_only.pcd", XyzHeader("0", "1", "binary_compressed"));
  EXPECT_TRUE(ReadPcd(a).points_sensor->empty());
  std::string text = XyzHeader("0", "1", "ascii");
  text.pop_back();
  const std::string b = WriteBytes("empty_no_newline.pcd", text);
  EXPECT_TRUE(ReadPcd(b).points_sensor->empty());
}

TEST(PcdTest, OrganizedCloudAndOtherTypesAreRead) {
  // 2 x 2 organized, x y z as doubles, an intensity field in between, no VIEWPOINT.
  const double pts[4][3] = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}, {-1, -2, -3}};
  std::string body;
  for (const auto& p : pts) {
    const std::uint16_t intensity = 7;
    body += Raw(&p[0], 8) + Raw(&intensity, 2) + Raw(&p[1], 16);
  }
  const std::string path = WriteBytes(
      "organized.pcd", "FIELDS x intensity y z\nSIZE 8 2 8 8\nTYPE F U F F\nCOUNT 1 1 1 1\n"
                       "WIDTH 2\nHEIGHT 2\nDATA binary\n" + body);
  const PcdScan s = ReadPcd(path);
  EXPECT_FALSE(s.has_viewpoint);
  EXPECT_TRUE(s.T_world_sensor.isApprox(Eigen::Isometry3d::Identity()));
  ASSERT_EQ(s.points_sensor->size(), 4u);
  EXPECT_EQ(s.points_sensor->height, 1u);
  EXPECT_EQ((*s.points_sensor)[3].y, -2.0f);
  EXPECT_EQ((*s.points_sensor)[2].z, 9.0f);
}

TEST(PcdTest, HeaderParserRejectsAHeadShorterThanItNeeds) {
  const std::string text = XyzHeader("1", "1", "ascii") + "1 2 3\n";
  EXPECT_THROW(ParsePcdHeader(std::string_view(text).substr(0, 10), text.size(), "x.pcd"),
               std::invalid_argument);
  const PcdHeader h = ParsePcdHeader(text, text.size(), "x.pcd");
  EXPECT_EQ(h.points, 1u);
  EXPECT_EQ(h.body_first_line, 12);
  EXPECT_EQ(h.body_bytes(), 6u);
}

}  // namespace
}  // namespace roomex::io
