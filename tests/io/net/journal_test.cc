#include "io/net/journal.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "io/net/frame.h"
#include "io/net/messages.h"
#include "tests/io/formats/test_scans.h"

namespace roomex::io {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Size of scan `id`'s record in the file.
uint64_t RecordBytes(const Scan& s) { return kFrameHeaderBytes + EncodeScan(s).size(); }

TEST(JournalTest, AppendedScansComeBackIdenticalAfterReopening) {
  const std::string path = (FreshDir("journal_roundtrip") / kJournalFileName).string();
  std::vector<Scan> scans;
  for (int i = 0; i < 6; ++i) scans.push_back(MakeTestScan(i, 50 * i));  // scan 0 is empty
  {
    Journal j(path);
    EXPECT_EQ(j.records(), 0);
    for (const Scan& s : scans) j.Append(s);
    EXPECT_EQ(j.records(), 6);
    EXPECT_EQ(j.size_bytes(), fs::file_size(path));
  }
  JournalRecovery rec;
  Journal j(path, {}, &rec);
  EXPECT_EQ(rec.status, JournalRecovery::Status::kOk) << rec.message;
  EXPECT_EQ(rec.dropped_bytes, 0u);
  EXPECT_EQ(j.records(), 6);
  ASSERT_EQ(rec.scans.size(), scans.size());
  for (std::size_t i = 0; i < scans.size(); ++i) ExpectSameScan(scans[i], rec.scans[i]);
  // Appending after a reopen continues the same file.
  j.Append(MakeTestScan(6, 10));
  EXPECT_EQ(RecoverJournal(path).scans.size(), 7u);
}

TEST(JournalTest, AVisitorGetsTheRecordsOneAtATimeWithTheSameCounts) {
  const std::string path = (FreshDir("journal_visitor") / kJournalFileName).string();
  std::vector<Scan> scans;
  for (int i = 0; i < 3; ++i) scans.push_back(MakeTestScan(i, 20 + i));
  {
    Journal j(path);
    for (const Scan& s : scans) j.Append(s);
  }
  // A torn tail: half of a fourth record.
  const std::string fourth = EncodeFrame(MessageType::kScan, EncodeScan(MakeTestScan(3, 20)));
  std::ofstream(path, std::ios::binary | std::ios::app) << fourth.substr(0, fourth.size() / 2);

  std::vector<Scan> visited;
  const JournalRecovery streamed =
      RecoverJournal(path, {}, [&](Scan&& s) { visited.push_back(std::move(s)); });
  EXPECT_EQ(streamed.status, JournalRecovery::Status::kTornTail);
  EXPECT_TRUE(streamed.scans.empty());
  EXPECT_EQ(streamed.records, 3);
  ASSERT_EQ(visited.size(), 3u);
  for (std::size_t i = 0; i < scans.size(); ++i) ExpectSameScan(scans[i], visited[i]);
  const JournalRecovery kept = RecoverJournal(path);
  EXPECT_EQ(kept.records, 3);
  EXPECT_EQ(kept.scans.size(), 3u);
  EXPECT_EQ(kept.valid_bytes, streamed.valid_bytes);

  // Opening for append without keeping the scans: counts and truncation as before.
  JournalOptions lean;
  lean.keep_recovered_scans = false;
  JournalRecovery rec;
  Journal j(path, lean, &rec);
  EXPECT_TRUE(rec.scans.empty());
  EXPECT_EQ(rec.records, 3);
  EXPECT_EQ(j.records(), 3);
  EXPECT_EQ(fs::file_size(path), rec.valid_bytes);
}

TEST(JournalTest, MissingFileIsAnEmptyJournal) {
  const std::string path = (FreshDir("journal_missing") / kJournalFileName).string();
  const JournalRecovery rec = RecoverJournal(path);
  EXPECT_EQ(rec.status, JournalRecovery::Status::kOk);
  EXPECT_TRUE(rec.scans.empty());
  EXPECT_FALSE(fs::exists(path));  // reading never creates
}

TEST(JournalTest, TornTailIsDroppedAndTheRestKept) {
  const fs::path dir = FreshDir("journal_torn");
  const std::string path = (dir / kJournalFileName).string();
  std::vector<Scan> scans = {MakeTestScan(0, 30), MakeTestScan(1, 40), MakeTestScan(2, 20)};
  {
    Journal j(path);
    for (const Scan& s : scans) j.Append(s);
  }
  const uint64_t full = fs::file_size(path);
  const uint64_t last = RecordBytes(scans[2]);
  // Cut inside the last record's header, just after it, and inside its payload.
  for (const uint64_t keep : {uint64_t{1}, uint64_t{15}, uint64_t{16}, last / 2, last - 1}) {
    const std::string copy = (dir / ("cut_" + std::to_string(keep))).string();
    fs::copy_file(path, copy);
    fs::resize_file(copy, full - last + keep);
    const JournalRecovery rec = RecoverJournal(copy);
    EXPECT_EQ(rec.status, JournalRecovery::Status::kTornTail) << "keep " << keep;
    ASSERT_EQ(rec.scans.size(), 2u) << "keep " << keep;
    ExpectSameScan(scans[1], rec.scans[1]);
    EXPECT_EQ(rec.dropped_bytes, keep);
    EXPECT_EQ(rec.valid_bytes, full - last);
    EXPECT_NE(rec.message.find("torn tail after record 2"), std::string::npos) << rec.message;
    EXPECT_NE(rec.message.find(std::to_string(keep) + " bytes dropped"), std::string::npos)
        << rec.message;
    // Opening for append cuts the torn tail; a new scan follows the two kept ones.
    {
      Journal j(copy);
      EXPECT_EQ(fs::file_size(copy), full - last);
      j.Append(scans[2]);
    }
    const JournalRecovery again = RecoverJournal(copy);
    EXPECT_EQ(again.status, JournalRecovery::Status::kOk) << again.message;
    ASSERT_EQ(again.scans.size(), 3u);
    ExpectSameScan(scans[2], again.scans[2]);
  }
}

TEST(JournalTest, TornFileHeaderStartsTheJournalAfresh) {
  const std::string path = (FreshDir("journal_torn_header") / kJournalFileName).string();
  { std::ofstream(path, std::ios::binary) << "RMX"; }
  const JournalRecovery rec = RecoverJournal(path);
  EXPECT_EQ(rec.status, JournalRecovery::Status::kTornTail);
  EXPECT_EQ(rec.dropped_bytes, 3u);
  {
    Journal j(path);
    j.Append(MakeTestScan(0, 5));
  }
  EXPECT_EQ(RecoverJournal(path).scans.size(), 1u);
}

TEST(JournalTest, CorruptRecordInTheMiddleStopsRecoveryThereAndNamesIt) {
  const std::string path = (FreshDir("journal_corrupt") / kJournalFileName).string();
  std::vector<Scan> scans = {MakeTestScan(0, 10), MakeTestScan(1, 10), MakeTestScan(2, 10),
                             MakeTestScan(3, 10)};
  {
    Journal j(path);
    for (const Scan& s : scans) j.Append(s);
  }
  const uint64_t size = fs::file_size(path);
  const uint64_t record1 = kJournalHeaderBytes + RecordBytes(scans[0]);
  {
    std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(static_cast<std::streamoff>(record1 + 100));  // inside record 1's payload
    f.put('\x5a');
  }
  const JournalRecovery rec = RecoverJournal(path);
  EXPECT_EQ(rec.status, JournalRecovery::Status::kCorrupt);
  ASSERT_EQ(rec.scans.size(), 1u);  // records after the damage are not trusted
  ExpectSameScan(scans[0], rec.scans[0]);
  EXPECT_EQ(rec.corrupt_record, 1);
  EXPECT_EQ(rec.corrupt_offset, record1);
  EXPECT_EQ(rec.dropped_bytes, size - record1);
  EXPECT_NE(rec.message.find("record 1 at byte offset " + std::to_string(record1) +
                             " is corrupt (bad_crc"),
            std::string::npos)
      << rec.message;
  // Appending is refused and the file is left as it was, for inspection.
  try {
    Journal j(path);
    FAIL() << "a corrupt journal was opened for append";
  } catch (const JournalError& e) {
    EXPECT_NE(std::string(e.what()).find("refusing to append"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fs::file_size(path), size);
}

TEST(JournalTest, DamagedLengthFieldIsCorruptNotATornTail) {
  const std::string path = (FreshDir("journal_bad_length") / kJournalFileName).string();
  {
    Journal j(path);
    j.Append(MakeTestScan(0, 10));
    j.Append(MakeTestScan(1, 10));
  }
  {
    // Record 1's length field (bytes 8..11 of its frame) claims 4 GB.
    std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(
        static_cast<std::streamoff>(kJournalHeaderBytes + RecordBytes(MakeTestScan(0, 10)) + 8));
    f.write("\xff\xff\xff\xff", 4);
  }
  const JournalRecovery rec = RecoverJournal(path);
  EXPECT_EQ(rec.status, JournalRecovery::Status::kCorrupt);
  EXPECT_EQ(rec.corrupt_record, 1);
  EXPECT_NE(rec.message.find("too_large"), std::string::npos) << rec.message;
}

// Ten records; the journal's bytes and where each record starts.
struct TenRecords {
  std::string path;
  std::vector<Scan> scans;
  std::vector<uint64_t> starts;
  uint64_t size = 0;
};
TenRecords WriteTenRecords(const std::string& dir_name) {
  TenRecords t;
  t.path = (FreshDir(dir_name) / kJournalFileName).string();
  Journal j(t.path);
  uint64_t at = kJournalHeaderBytes;
  for (int i = 0; i < 10; ++i) {
    t.scans.push_back(MakeTestScan(i, 200 + 10 * i));
    j.Append(t.scans.back());
    t.starts.push_back(at);
    at += RecordBytes(t.scans.back());
  }
  t.size = at;
  return t;
}
void Overwrite(const std::string& path, uint64_t offset, const std::string& bytes) {
  std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
  f.seekp(static_cast<std::streamoff>(offset));
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}
// A corrupt journal: recovery names record `k`, opening for append is refused, and the
// file is left byte for byte as it was.
void ExpectRefusedUntouched(const TenRecords& t, int k, const std::string& why) {
  const std::string before = [&] {
    std::ifstream in(t.path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  const JournalRecovery rec = RecoverJournal(t.path);
  EXPECT_EQ(rec.status, JournalRecovery::Status::kCorrupt) << rec.message;
  EXPECT_EQ(rec.corrupt_record, k) << rec.message;
  EXPECT_EQ(rec.corrupt_offset, t.starts[k]);
  EXPECT_NE(rec.message.find(why), std::string::npos) << rec.message;
  EXPECT_THROW(Journal{t.path}, JournalError);
  std::ifstream in(t.path, std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), before)
      << "a corrupt journal was changed";
}

// One flipped bit in a length field used to read as a torn tail: the file was cut back to
// the damaged record and every acknowledged scan after it was lost.
TEST(JournalTest, AFlippedLengthBitWithRecordsAfterItIsCorruptionAndNothingIsCut) {
  const TenRecords t = WriteTenRecords("journal_flipped_length");
  const uint64_t length_at = t.starts[1] + 8;
  std::ifstream in(t.path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(length_at + 2));
  const char byte = static_cast<char>(in.get());
  in.close();
  // Bit 20 of the length: the record now claims ~1 MB more than the whole file holds.
  Overwrite(t.path, length_at + 2, std::string(1, static_cast<char>(byte ^ 0x10)));
  ExpectRefusedUntouched(t, 1, "a valid record follows at byte offset " +
                                   std::to_string(t.starts[2]));
}

TEST(JournalTest, AFlippedTypeByteIsCorruption) {
  const TenRecords t = WriteTenRecords("journal_flipped_type");
  Overwrite(t.path, t.starts[4] + 5, std::string(1, static_cast<char>(static_cast<uint8_t>(MessageType::kScan) ^ 0x01)));
  ExpectRefusedUntouched(t, 4, "corrupt");
}

TEST(JournalTest, ATruncatedRecordInTheMiddleIsCorruption) {
  TenRecords t = WriteTenRecords("journal_truncated_middle");
  // Record 3 loses its last 100 bytes; records 4..9 follow it directly.
  std::ifstream in(t.path, std::ios::binary);
  std::string bytes(std::istreambuf_iterator<char>(in), {});
  in.close();
  bytes.erase(t.starts[4] - 100, 100);
  { std::ofstream(t.path, std::ios::binary | std::ios::trunc) << bytes; }
  ExpectRefusedUntouched(t, 3, "corrupt");
}

TEST(JournalTest, OnlyTheLastIncompleteRecordIsATornTail) {
  const TenRecords t = WriteTenRecords("journal_only_last_torn");
  fs::resize_file(t.path, t.size - 50);
  const JournalRecovery rec = RecoverJournal(t.path);
  EXPECT_EQ(rec.status, JournalRecovery::Status::kTornTail) << rec.message;
  EXPECT_EQ(rec.records, 9);
  { Journal j(t.path); }
  EXPECT_EQ(fs::file_size(t.path), t.starts[9]);
}

TEST(JournalTest, AFileThatIsNotAJournalIsRefused) {
  const std::string path = (FreshDir("journal_not") / kJournalFileName).string();
  { std::ofstream(path) << "# .PCD v0.7 - Point Cloud Data file format\n"; }
  EXPECT_THROW(RecoverJournal(path), JournalError);
  try {
    Journal j(path);
    FAIL();
  } catch (const JournalError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": not a roomex journal"), std::string::npos)
        << e.what();
  }
}

// A writer process acknowledges each scan (on a pipe) only after Append returned, and is
// killed with SIGKILL at an arbitrary moment: every acknowledged scan is recovered.
TEST(JournalTest, EveryAcknowledgedScanSurvivesKillMinus9) {
  const fs::path dir = FreshDir("journal_kill");
  const std::string path = (dir / kJournalFileName).string();
  for (int round = 0; round < 3; ++round) {
    fs::remove(path);
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(fds[0]);
      try {
        Journal j(path);
        for (int id = 0;; ++id) {
          j.Append(MakeTestScan(id, 2000 + 37 * id));
          const char ack = 'a';
          if (::write(fds[1], &ack, 1) != 1) ::_exit(2);
        }
      } catch (...) {
        ::_exit(3);
      }
    }
    ::close(fds[1]);
    int acked = 0;
    const int kill_after = 5 + 7 * round;
    char c;
    while (acked < kill_after && ::read(fds[0], &c, 1) == 1) ++acked;
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    // Acks already in the pipe were sent before the kill: they count too.
    while (::read(fds[0], &c, 1) == 1) ++acked;
    ::close(fds[0]);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the writer ended on its own: " << status;

    const JournalRecovery rec = RecoverJournal(path);
    ASSERT_NE(rec.status, JournalRecovery::Status::kCorrupt) << rec.message;
    ASSERT_GE(static_cast<int>(rec.scans.size()), acked) << "round " << round;
    for (std::size_t i = 0; i < rec.scans.size(); ++i) {
      ExpectSameScan(MakeTestScan(static_cast<int>(i), 2000 + 37 * static_cast<int>(i)),
                     rec.scans[i]);
    }
    // A restarted writer goes on from there.
    Journal j(path);
    EXPECT_EQ(j.records(), static_cast<int>(rec.scans.size()));
  }
}

}  // namespace
}  // namespace roomex::io
