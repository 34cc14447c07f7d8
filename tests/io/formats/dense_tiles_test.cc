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
  files.Append({-3, 5}, voxels);
  const std::vector<DenseVoxel> back = files.Read({-3, 5});
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].key, 99u);
  EXPECT_EQ(back[1].sum[0], 4095u);
  EXPECT_EQ(back[0].count, 4u);
  files.Remove({-3, 5});
  EXPECT_THROW(files.Read({-3, 5}), std::runtime_error);
}

// Each append is a chunk of its own; the tile reads back as all of them in order (the
// same voxel twice is the model's to sum), a replace leaves one chunk, and a second
// chunk torn short is named.
TEST(DenseTileFilesTest, AppendsComeBackInOrderAndATornLastChunkIsNamed) {
  DenseTileFiles files(Dir("tiles_appends"));
  files.Append({2, -1}, {{7, {1, 1, 1}, 1}, {8, {2, 2, 2}, 2}});
  files.Append({2, -1}, {{7, {3, 3, 3}, 3}});
  const std::vector<DenseVoxel> back = files.Read({2, -1});
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[2].key, 7u);
  EXPECT_EQ(back[2].count, 3u);
  EXPECT_EQ(back[1].sum[1], 2u);
  const fs::path path = fs::path(files.dir()) / "tile_2_-1.bin";
  files.Replace({2, -1}, {{7, {4, 4, 4}, 4}});  // a compaction: one chunk
  ASSERT_EQ(files.Read({2, -1}).size(), 1u);
  EXPECT_EQ(files.Read({2, -1})[0].count, 4u);
  files.Append({2, -1}, {{9, {1, 1, 1}, 1}});
  fs::resize_file(path, fs::file_size(path) - 4);
  try {
    files.Read({2, -1});
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("chunk 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

TEST(DenseTileFilesTest, ADamagedTileIsAnErrorNamingItsFile) {
  DenseTileFiles files(Dir("tiles_damaged"));
  files.Append({0, 0}, std::vector<DenseVoxel>(10, DenseVoxel{5, {0, 0, 0}, 1}));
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
    first.Append({1, 1}, {{1, {0, 0, 0}, 1}});
  }
  DenseTileFiles second(dir);
  EXPECT_THROW(second.Read({1, 1}), std::runtime_error);
}

}  // namespace
}  // namespace roomex::io
