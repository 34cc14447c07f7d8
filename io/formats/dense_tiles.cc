#include "io/formats/dense_tiles.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <system_error>

#include "io/formats/atomic_file.h"

namespace roomex::io {
namespace fs = std::filesystem;
namespace {
constexpr char kMagic[4] = {'R', 'X', 'D', 'T'};
constexpr std::uint32_t kVersion = 1;
// A tile holds at most (tile_m / voxel_size_m)^2 columns: 1e9 voxels is far past any
// tile the options allow in memory, and bounds what a damaged count may ask for.
constexpr std::uint64_t kMaxVoxels = 1000000000ULL;
}  // namespace

DenseTileFiles::DenseTileFiles(std::string dir) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::remove_all(dir_, ec);
  fs::create_directories(dir_, ec);
  if (ec) throw std::runtime_error(dir_ + ": cannot create the dense model's tile folder: " + ec.message());
}

std::string DenseTileFiles::PathOf(const DenseTileKey& t) const {
  return (fs::path(dir_) / ("tile_" + std::to_string(t.x) + "_" + std::to_string(t.y) + ".bin"))
      .string();
}

void DenseTileFiles::Write(const DenseTileKey& tile, const std::vector<DenseVoxel>& voxels) {
  std::string bytes(kMagic, sizeof(kMagic));
  const std::uint32_t version = kVersion;
  const std::uint64_t n = voxels.size();
  bytes.append(reinterpret_cast<const char*>(&version), sizeof(version));
  bytes.append(reinterpret_cast<const char*>(&n), sizeof(n));
  bytes.append(reinterpret_cast<const char*>(voxels.data()), voxels.size() * sizeof(DenseVoxel));
  WriteFileAtomic(PathOf(tile), bytes);
}

std::vector<DenseVoxel> DenseTileFiles::Read(const DenseTileKey& tile) const {
  const std::string path = PathOf(tile);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the dense model's tile");
  char magic[4];
  std::uint32_t version = 0;
  std::uint64_t n = 0;
  in.read(magic, sizeof(magic));
  in.read(reinterpret_cast<char*>(&version), sizeof(version));
  in.read(reinterpret_cast<char*>(&n), sizeof(n));
  if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0 || version != kVersion)
    throw std::runtime_error(path + ": not a dense model tile of this version");
  if (n > kMaxVoxels) throw std::runtime_error(path + ": declares " + std::to_string(n) + " voxels");
  std::vector<DenseVoxel> voxels(n);
  in.read(reinterpret_cast<char*>(voxels.data()), static_cast<std::streamsize>(n * sizeof(DenseVoxel)));
  if (!in) throw std::runtime_error(path + ": truncated (" + std::to_string(n) + " voxels declared)");
  return voxels;
}

void DenseTileFiles::Remove(const DenseTileKey& tile) {
  std::error_code ec;
  fs::remove(PathOf(tile), ec);
}

}  // namespace roomex::io
