#include "io/formats/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/mount.h>

#include <cerrno>
#include <cstring>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace roomex::io {
namespace {
namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / "roomex_atomic_test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(AtomicFileTest, ReplacesTheFileWholeAndLeavesNoTemporary) {
  const fs::path dir = FreshDir("replace");
  const fs::path file = dir / "report.json";
  WriteFileAtomic(file.string(), "old");
  WriteFileAtomic(file.string(), "new text");
  EXPECT_EQ(Slurp(file), "new text");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicFileTest, AFailedWriteNamesTheFileAndTheOsError) {
  const fs::path dir = FreshDir("missing");
  const std::string path = (dir / "no_such_folder" / "x.txt").string();
  try {
    WriteFileAtomic(path, "text");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  }
}

TEST(AtomicFileTest, AStreamWriterThatThrowsLeavesNeitherFileNorTemporary) {
  const fs::path dir = FreshDir("throws");
  const fs::path file = dir / "model.ot";
  EXPECT_THROW(WriteFileAtomicStream(file.string(),
                                     [](std::ostream& s) {
                                       s << "half a tree";
                                       throw std::runtime_error("writer failed");
                                     }),
               std::runtime_error);
  EXPECT_TRUE(fs::is_empty(dir));
  WriteFileAtomicStream(file.string(), [](std::ostream& s) { s << "whole"; });
  EXPECT_EQ(Slurp(file), "whole");
}

// A full disk (a 256 KiB tmpfs, when this process may mount one): the error names the
// file and ENOSPC, and neither the file nor a temporary is left behind.
TEST(AtomicFileTest, ADiskFullErrorNamesTheFileAndLeavesNothingBehind) {
  const fs::path dir = FreshDir("full_disk");
  if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=256k") != 0)
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root): " << std::strerror(errno);
  const std::string path = (dir / "model.ply").string();
  try {
    WriteFileAtomic(path, std::string(1 << 20, 'x'));
    ADD_FAILURE() << "1 MiB fitted into 256 KiB";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": write failed: ", 0), 0u) << what;
    EXPECT_NE(what.find("No space left on device"), std::string::npos) << what;
  }
  EXPECT_TRUE(fs::is_empty(dir));
  try {
    WriteFileAtomicStream(path, [](std::ostream& s) {
      const std::string chunk(64 << 10, 'y');
      for (int i = 0; i < 16; ++i) s << chunk;
    });
    ADD_FAILURE() << "1 MiB streamed into 256 KiB";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": write failed", 0), 0u) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir));
  ::umount(dir.c_str());
}

TEST(AtomicFileTest, TemporaryNamesAreUniquePerCall) {
  EXPECT_NE(TemporaryPathFor("a"), TemporaryPathFor("a"));
}

}  // namespace
}  // namespace roomex::io
