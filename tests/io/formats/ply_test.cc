#include "io/formats/ply.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "tests/io/formats/format_test_util.h"

namespace roomex::io {
namespace {

std::string WriteBytes(const std::string& name, const std::string& bytes) {
  return test::TempFile("roomex_ply_test", name, bytes);
}

// The bytes of `v`, reversed for big-endian.
template <typename T>
std::string Bytes(T v, bool big_endian = false) {
  std::string s(reinterpret_cast<const char*>(&v), sizeof(T));
  if (big_endian) std::reverse(s.begin(), s.end());
  return s;
}

std::string ErrorOf(const std::string& path) {
  return test::ErrorOf([&] { ReadPly(path); });
}

using test::ExpectContains;

TEST(PlyTest, BinaryRoundTripIsExact) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  Cloud cloud;
  for (int i = 0; i < 2000; ++i) cloud.push_back(pcl::PointXYZ(u(rng), u(rng), u(rng)));
  const std::string path = WriteBytes("round_trip.ply", "");
  WritePlyBinary(path, cloud);
  const PlyCloud back = ReadPly(path);
  EXPECT_EQ(back.vertices_in_file, 2000u);
  ASSERT_EQ(back.points->size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ((*back.points)[i].x, cloud[i].x);
    EXPECT_EQ((*back.points)[i].y, cloud[i].y);
    EXPECT_EQ((*back.points)[i].z, cloud[i].z);
  }
}

TEST(PlyTest, AsciiWithOtherPropertiesAndAFaceElement) {
  const std::string path = WriteBytes(
      "ascii.ply",
      "ply\r\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\nproperty float x\n"
      "property uchar red\nproperty float y\nproperty list uchar int ring\nproperty double z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "1 255 2 2 7 8 3\n4.5 0 5 0 6\n-1e1 1 nan 1 9 0\n3 0 1 2\n");
  const PlyCloud c = ReadPly(path);
  EXPECT_EQ(c.vertices_in_file, 3u);
  EXPECT_EQ(c.dropped_nonfinite, 1u);
  ASSERT_EQ(c.points->size(), 2u);
  EXPECT_EQ((*c.points)[0].x, 1.0f);
  EXPECT_EQ((*c.points)[0].y, 2.0f);
  EXPECT_EQ((*c.points)[0].z, 3.0f);
  EXPECT_EQ((*c.points)[1].x, 4.5f);
  EXPECT_EQ((*c.points)[1].z, 6.0f);
}

TEST(PlyTest, BigAndLittleEndianWithAFaceElementBeforeTheVertices) {
  for (bool big : {true, false}) {
    SCOPED_TRACE(big ? "big endian" : "little endian");
    std::string body;
    // Two faces first: a list of 3 and a list of 4 vertex indices.
    body += Bytes<std::uint8_t>(3);
    for (int k = 0; k < 3; ++k) body += Bytes<std::int32_t>(k, big);
    body += Bytes<std::uint8_t>(4);
    for (int k = 0; k < 4; ++k) body += Bytes<std::int32_t>(k, big);
    // Vertices: double x, short intensity, double y, double z.
    const double v[2][3] = {{1.25, -2.5, 3.0}, {100.0, 200.0, -300.0}};
    for (const auto& p : v)
      body += Bytes(p[0], big) + Bytes<std::int16_t>(-5, big) + Bytes(p[1], big) + Bytes(p[2], big);
    const std::string path = WriteBytes(
        big ? "big.ply" : "little.ply",
        std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
            " 1.0\nelement face 2\nproperty list uchar int vertex_indices\nelement vertex 2\n"
            "property double x\nproperty short intensity\nproperty double y\nproperty double z\n"
            "end_header\n" + body);
    const PlyCloud c = ReadPly(path);
    ASSERT_EQ(c.points->size(), 2u);
    EXPECT_EQ((*c.points)[0].x, 1.25f);
    EXPECT_EQ((*c.points)[0].y, -2.5f);
    EXPECT_EQ((*c.points)[1].z, -300.0f);
  }
}

TEST(PlyBadInputTest, TruncatedBinaryBody) {
  std::string body;
  for (int i = 0; i < 5; ++i) body += Bytes(1.0f) + Bytes(2.0f) + Bytes(3.0f);
  body.resize(body.size() - 2);
  const std::string path = WriteBytes(
      "truncated.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\n"
                       "property float y\nproperty float z\nend_header\n" + body);
  EXPECT_EQ(ErrorOf(path), path + ": element vertex: 5 of at least 12 bytes cannot fit in the 58 "
                                  "bytes left of the file (truncated)");
  // A list whose count runs past the end.
  const std::string list = WriteBytes(
      "truncated_list.ply", "ply\nformat binary_little_endian 1.0\nelement face 1\n"
                            "property list uchar int idx\nelement vertex 0\nproperty float x\n"
                            "property float y\nproperty float z\nend_header\n" + Bytes<std::uint8_t>(200) +
                            Bytes<std::int32_t>(1));
  EXPECT_EQ(ErrorOf(list), list + ": face 0 of 1: the body ends inside it (truncated)");
  // A huge vertex count in a tiny file: refused before anything is allocated.
  const std::string huge = WriteBytes(
      "huge.ply", "ply\nformat ascii 1.0\nelement vertex 18446744073709551615\nproperty float x\n"
                  "property float y\nproperty float z\nend_header\n1 2 3\n");
  ExpectContains(ErrorOf(huge), huge + ": element vertex: 18446744073709551615 of at least 6 bytes");
  const std::string ascii = WriteBytes(
      "truncated_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                             "property float y\nproperty float z\nend_header\n1.0 2.0 3.0\n4.0 5.0 6.0\n7.0 8.0\n");
  EXPECT_EQ(ErrorOf(ascii), ascii + ": vertex 2 of 3: the body ends inside it (truncated)");
}

TEST(PlyBadInputTest, BadHeaders) {
  const std::string tail = "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
  const std::string a = WriteBytes("not_ply.ply", "plx\nformat ascii 1.0\n" + tail);
  EXPECT_EQ(ErrorOf(a), a + ": header: the first line is not 'ply'");
  const std::string b = WriteBytes("bad_format.ply", "ply\nformat binary_middle_endian 1.0\n" + tail);
  EXPECT_EQ(ErrorOf(b), b + ": header line 2: unknown format 'binary_middle_endian'");
  const std::string c = WriteBytes("bad_type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty flaot x\n");
  EXPECT_EQ(ErrorOf(c), c + ": header line 4: unknown property type 'flaot'");
  const std::string d = WriteBytes("no_end.ply", "ply\nformat ascii 1.0\nelement vertex 1\n");
  EXPECT_EQ(ErrorOf(d), d + ": header: no end_header (truncated)");
  const std::string e = WriteBytes("no_z.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                               "property float y\nend_header\n1 2\n");
  EXPECT_EQ(ErrorOf(e), e + ": element vertex has no property z");
  const std::string f = WriteBytes("no_format.ply", "ply\n" + tail);
  EXPECT_EQ(ErrorOf(f), f + ": header: no format line");
  const std::string g = WriteBytes("no_vertex.ply", "ply\nformat ascii 1.0\nelement face 0\n"
                                                    "property list uchar int idx\nend_header\n");
  EXPECT_EQ(ErrorOf(g), g + ": header has no element vertex");
  const std::string h = WriteBytes("empty.ply", "");
  EXPECT_EQ(ErrorOf(h), h + ": empty file (0 bytes), not a PLY");
  const std::string i = WriteBytes("count_word.ply", "ply\nformat ascii 1.0\nelement vertex -3\n");
  EXPECT_EQ(ErrorOf(i), i + ": header line 3: element vertex count '-3' is not a non-negative 64-bit integer");
  const std::string j = WriteBytes("bad_value.ply", "ply\nformat ascii 1.0\n" + tail.substr(0, tail.size() - 6) + "1 y 3\n");
  EXPECT_EQ(ErrorOf(j), j + ": vertex 0: value 'y' of property y is not a number");
}

TEST(PlyTest, ZeroVerticesIsAValidEmptyCloud) {
  const std::string path = WriteBytes(
      "zero.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n"
                  "property float y\nproperty float z\nend_header\n");
  const PlyCloud c = ReadPly(path);
  EXPECT_TRUE(c.points->empty());
  EXPECT_EQ(c.vertices_in_file, 0u);
}

}  // namespace
}  // namespace roomex::io
