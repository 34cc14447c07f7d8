#include "io/formats/dense_tiles.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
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

namespace {
std::string Chunk(const std::vector<DenseVoxel>& voxels) {
  std::string bytes(kMagic, sizeof(kMagic));
  const std::uint32_t version = kVersion;
  const std::uint64_t n = voxels.size();
  bytes.append(reinterpret_cast<const char*>(&version), sizeof(version));
  bytes.append(reinterpret_cast<const char*>(&n), sizeof(n));
  bytes.append(reinterpret_cast<const char*>(voxels.data()), voxels.size() * sizeof(DenseVoxel));
  return bytes;
}
}  // namespace

void DenseTileFiles::Append(const DenseTileKey& tile, const std::vector<DenseVoxel>& voxels) {
  const std::string path = PathOf(tile);
  if (torn_.count(tile)) throw std::runtime_error(path + ": torn by an earlier failed write");
  const std::string bytes = Chunk(voxels);
  // Scratch: the folder is emptied when a session opens, so no fsync.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path + ": cannot open the dense model's tile: " + std::strerror(errno));
  const off_t before = ::lseek(fd, 0, SEEK_END);
  auto fail = [&](int err) {
    // Cut the file back to its last whole chunk (by name: fd may be closed already).
    if (before < 0 || ::truncate(path.c_str(), before) != 0) torn_.insert(tile);
    throw std::runtime_error(path + ": write failed: " + std::strerror(err));
  };
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const int err = w < 0 ? errno : EIO;
      ::close(fd);
      fail(err);
    }
    done += static_cast<std::size_t>(w);
  }
  if (::close(fd) != 0) fail(errno);
}

void DenseTileFiles::Replace(const DenseTileKey& tile, const std::vector<DenseVoxel>& voxels) {
  WriteFileAtomic(PathOf(tile), Chunk(voxels), FileSync::kNoSync);  // scratch, as above
  torn_.erase(tile);
}

std::vector<DenseVoxel> DenseTileFiles::Read(const DenseTileKey& tile) const {
  const std::string path = PathOf(tile);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the dense model's tile");
  if (torn_.count(tile)) throw std::runtime_error(path + ": torn by an earlier failed write");
  in.seekg(0, std::ios::end);
  const std::streamoff file_bytes = in.tellg();
  in.seekg(0, std::ios::beg);
  if (!in || file_bytes < 0) throw std::runtime_error(path + ": cannot read the dense model's tile");
  std::vector<DenseVoxel> voxels;
  for (int chunk = 0; in.peek() != std::char_traits<char>::eof(); ++chunk) {
    char magic[4];
    std::uint32_t version = 0;
    std::uint64_t n = 0;
    in.read(magic, sizeof(magic));
    in.read(reinterpret_cast<char*>(&version), sizeof(version));
    in.read(reinterpret_cast<char*>(&n), sizeof(n));
    if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0 || version != kVersion)
      throw std::runtime_error(path + ": chunk " + std::to_string(chunk) +
                               " is not a dense model tile of this version");
    const std::uint64_t left = static_cast<std::uint64_t>(file_bytes - in.tellg());
    if (n > kMaxVoxels || voxels.size() + n > kMaxVoxels)
      throw std::runtime_error(path + ": chunk " + std::to_string(chunk) + " declares " +
                               std::to_string(n) + " voxels");
    if (n * sizeof(DenseVoxel) > left)  // refused before anything is allocated
      throw std::runtime_error(path + ": truncated (chunk " + std::to_string(chunk) + " declares " +
                               std::to_string(n) + " voxels, " + std::to_string(left) +
                               " bytes are left)");
    const std::size_t at = voxels.size();
    voxels.resize(at + n);
    in.read(reinterpret_cast<char*>(voxels.data() + at), static_cast<std::streamsize>(n * sizeof(DenseVoxel)));
    if (!in)
      throw std::runtime_error(path + ": truncated (chunk " + std::to_string(chunk) + ", " +
                               std::to_string(n) + " voxels declared)");
  }
  return voxels;
}

void DenseTileFiles::Remove(const DenseTileKey& tile) {
  std::error_code ec;
  fs::remove(PathOf(tile), ec);
}

}  // namespace roomex::io
