#include "io/formats/atomic_file.h"

#include <gtest/gtest.h>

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

TEST(AtomicFileTest, TemporaryNamesAreUniquePerCall) {
  EXPECT_NE(TemporaryPathFor("a"), TemporaryPathFor("a"));
}

}  // namespace
}  // namespace roomex::io
