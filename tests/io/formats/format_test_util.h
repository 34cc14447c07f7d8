// Helpers shared by the file-format tests (pcd, ply, poses, sequence).
#pragma once

#include <gtest/gtest.h>

#include <exception>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "io/formats/pcd_header.h"  // FormatError
#include "stages/types.h"

namespace roomex::io::test {

// Writes `bytes` to TempDir()/folder/name and returns the path.
inline std::string TempFile(const std::string& folder, const std::string& name,
                            const std::string& bytes) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / folder;
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// n points uniform in [-half_extent_m, half_extent_m]^3, seeded.
inline Cloud RandomCloud(int n, unsigned seed, float half_extent_m = 10.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-half_extent_m, half_extent_m);
  Cloud c;
  for (int i = 0; i < n; ++i) c.push_back(pcl::PointXYZ(u(rng), u(rng), u(rng)));
  return c;
}

// The message of the E that fn() throws, or "(no error)".
template <typename E = FormatError, typename Fn>
std::string ErrorOf(Fn fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  }
  return "(no error)";
}

inline void ExpectContains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << text << "' lacks '" << part << "'";
}

// Same points, bit for bit, in the same order.
inline void ExpectSameCloud(const Cloud& a, const Cloud& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].x, b[i].x) << i;
    EXPECT_EQ(a[i].y, b[i].y) << i;
    EXPECT_EQ(a[i].z, b[i].z) << i;
  }
}

}  // namespace roomex::io::test
