// The scan journal of `roomex serve`: every scan a driver sends is appended here and on
// disk before it is acknowledged, so a server killed at any moment (kill -9) restarts
// from the journal without losing an acknowledged scan.
//
// File layout: an 8-byte file header ("RMXJ", version u8 = 1, three zero bytes), then
// one record per scan. A record is a frame of io/frame.h (magic, type kScan, payload
// length, CRC-32 of header and payload) holding the scan payload of io/messages.h.
//
// Damage and what recovery does with it:
// - torn tail: the file ends inside the last record (a write cut by a crash), and no
//   valid record starts anywhere after it. That record was never acknowledged; it is
//   dropped, the bytes counted, and opening for append truncates the file back to the
//   last complete record. When a CRC-valid record does start after it (a flipped bit in
//   a length field makes a record look longer than the file), it is corruption instead.
// - corrupt record: a bad magic, CRC, type or scan payload (a disk fault, an edited file).
//   Recovery stops there: the records before it are returned, nothing after it is
//   trusted (frame boundaries past a damaged length cannot be), and the error names the
//   record index and its byte offset. Opening such a file for append is refused and the
//   file is left untouched, because appending would hide acknowledged scans behind it.
#pragma once

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/types.h"

namespace roomex::io {

inline constexpr char kJournalFileName[] = "journal.rmxj";  // in the run folder
inline constexpr std::size_t kJournalHeaderBytes = 8;

class JournalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct JournalOptions {
  uint32_t max_record_bytes = 256u << 20;  // bytes of one record's payload; larger is corrupt
  bool keep_recovered_scans = true;        // Journal(): false leaves JournalRecovery::scans
                                           // empty (stream them with a ScanVisitor instead)
  void Validate() const;                   // throws std::invalid_argument naming the field
};

struct JournalRecovery {
  enum class Status {
    kOk,        // every byte belongs to a complete record
    kTornTail,  // the file ends inside a record: that record is dropped
    kCorrupt,   // a damaged record: recovery stopped there
  };
  Status status = Status::kOk;
  std::vector<Scan> scans;      // the complete, valid records before any damage, in order
                                // (empty when they went to a visitor)
  int records = 0;              // how many there are
  uint64_t file_bytes = 0;      // size of the file
  uint64_t valid_bytes = 0;     // prefix of the file holding the header and those records
  uint64_t dropped_bytes = 0;   // file_bytes - valid_bytes: torn tail or unread after damage
  int corrupt_record = -1;      // kCorrupt: 0-based index of the damaged record
  uint64_t corrupt_offset = 0;  // kCorrupt: its byte offset in the file
  std::string message;          // what happened, naming the file; empty when kOk
};
const char* ToString(JournalRecovery::Status s);

// Reads the journal at `path` without changing it. A missing or empty file is an empty
// journal. Throws JournalError when the file cannot be read or is not a journal.
JournalRecovery RecoverJournal(const std::string& path, const JournalOptions& options = {});
// The same, handing each valid record to `visit` as it is read, so that only one scan is
// in memory at a time; `scans` stays empty. The records before a damaged one are visited
// before the damage is found: open the Journal first (it refuses a corrupt file).
using ScanVisitor = std::function<void(Scan&&)>;
JournalRecovery RecoverJournal(const std::string& path, const JournalOptions& options,
                               const ScanVisitor& visit);

// Append-only writer. Not copyable; one writer per file.
class Journal {
 public:
  // Opens `path` for appending, creating it (then syncing the file and its directory)
  // when absent. An existing journal is recovered first and its scans returned in
  // `recovered` (optional); a torn tail is truncated away and the file synced. Throws
  // JournalError naming the file when it is corrupt, not a journal, or cannot be opened.
  explicit Journal(const std::string& path, const JournalOptions& options = {},
                   JournalRecovery* recovered = nullptr);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  // Appends one scan and returns only after it is on disk (write, then fdatasync).
  // Throws JournalError naming the file and the scan; after a failed write the file is
  // cut back to its previous end, so the journal stays readable.
  void Append(const Scan& scan);

  const std::string& path() const { return path_; }
  int records() const { return records_; }  // recovered + appended
  uint64_t size_bytes() const { return size_bytes_; }

 private:
  std::string path_;
  JournalOptions options_;
  int fd_ = -1;
  int records_ = 0;
  uint64_t size_bytes_ = 0;
};

}  // namespace roomex::io
