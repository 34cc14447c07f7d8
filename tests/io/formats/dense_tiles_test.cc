#include "io/formats/dense_tiles.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace roomex::io {
namespace {
namespace fs = std::filesystem;

std::string Dir(const std::string& name) { return (fs::path(::testing::TempDir()) / name).string(); }

TEST(DenseTileFilesTest, ATileComesBackAsItWasWritten) {
  DenseTileFiles files(Dir("tiles_round_trip"));
  const std::vector<DenseVoxel> voxels = {{1, {1, 2, 3}, 4}, {99, {4095, 0, 7}, 1}};
  files.Write({-3, 5}, voxels);
  const std::vector<DenseVoxel> back = files.Read({-3, 5});
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].key, 99u);
  EXPECT_EQ(back[1].sum[0], 4095u);
  EXPECT_EQ(back[0].count, 4u);
  files.Remove({-3, 5});
  EXPECT_THROW(files.Read({-3, 5}), std::runtime_error);
}

TEST(DenseTileFilesTest, ADamagedTileIsAnErrorNamingItsFile) {
  DenseTileFiles files(Dir("tiles_damaged"));
  files.Write({0, 0}, std::vector<DenseVoxel>(10, DenseVoxel{5, {0, 0, 0}, 1}));
  const fs::path path = fs::path(files.dir()) / "tile_0_0.bin";
  fs::resize_file(path, fs::file_size(path) - 8);  // truncated
  try {
    files.Read({0, 0});
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("tile_0_0.bin"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  const char huge[] = "RXDT\x01\0\0\0\xff\xff\xff\xff\xff\xff\xff\x7f";
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(huge, sizeof(huge) - 1);
  try {  // a huge count: refused, not allocated
    files.Read({0, 0});
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("declares"), std::string::npos) << e.what();
  }
}

TEST(DenseTileFilesTest, ANewSessionStartsWithoutTheOldTiles) {
  const std::string dir = Dir("tiles_fresh");
  {
    DenseTileFiles first(dir);
    first.Write({1, 1}, {{1, {0, 0, 0}, 1}});
  }
  DenseTileFiles second(dir);
  EXPECT_THROW(second.Read({1, 1}), std::runtime_error);
}

}  // namespace
}  // namespace roomex::io
