#include "io/net/journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "io/net/frame.h"
#include "io/net/messages.h"

namespace roomex::io {
namespace {

namespace fs = std::filesystem;

constexpr char kHeader[kJournalHeaderBytes] = {'R', 'M', 'X', 'J', 1, 0, 0, 0};
constexpr std::size_t kReadChunkBytes = 1 << 20;

std::string Errno() { return std::strerror(errno); }

// Writes all of `bytes` at the file's end (EINTR and short writes retried).
bool WriteAll(int fd, const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

void SyncDirectory(const std::string& file) {
  fs::path dir = fs::path(file).parent_path();
  if (dir.empty()) dir = ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) throw JournalError(dir.string() + ": cannot open the directory to sync: " + Errno());
  const int rc = ::fsync(dfd);
  const std::string why = rc != 0 ? Errno() : "";
  ::close(dfd);
  if (rc != 0) throw JournalError(dir.string() + ": cannot sync the directory: " + why);
}

// Whether a complete, CRC-valid scan frame starts at `at` in the file.
bool ValidRecordAt(std::ifstream& in, uint64_t at, uint64_t file_bytes,
                   const JournalOptions& options) {
  FrameDecoderOptions fo;
  fo.max_payload_bytes = options.max_record_bytes;
  FrameDecoder decoder(fo);
  in.clear();
  in.seekg(static_cast<std::streamoff>(at));
  std::string buf(static_cast<std::size_t>(std::min<uint64_t>(kReadChunkBytes, file_bytes - at)),
                  '\0');
  for (uint64_t left = file_bytes - at; left > 0;) {
    in.read(buf.data(), static_cast<std::streamsize>(std::min<uint64_t>(buf.size(), left)));
    const std::size_t n = static_cast<std::size_t>(in.gcount());
    if (n == 0) return false;
    left -= n;
    const FrameDecoder::Result fed = decoder.Feed(std::string_view(buf.data(), n));
    if (!fed.frames.empty()) return fed.frames.front().type == MessageType::kScan;
    if (!fed.ok()) return false;
  }
  return false;
}

// The offset of the first complete, CRC-valid scan frame that starts after `from`
// (exclusive), or -1 when none does. A record whose length runs past the end of the
// file is a torn tail only when nothing valid follows it: a flipped bit in a length
// field looks the same, and is told apart by the records after it.
int64_t NextValidRecordAfter(const std::string& path, uint64_t from, uint64_t file_bytes,
                             const JournalOptions& options) {
  constexpr int kMaxCandidates = 4096;  // magic look-alikes checked at most
  std::ifstream scan(path, std::ios::binary);
  std::ifstream probe(path, std::ios::binary);
  if (!scan || !probe) throw JournalError(path + ": cannot reopen the journal to check its tail");
  const std::string_view magic(kFrameMagic, 4);
  std::string buf;
  int candidates = 0;
  for (uint64_t base = from + 1; base + kFrameHeaderBytes <= file_bytes;) {
    buf.assign(static_cast<std::size_t>(std::min<uint64_t>(kReadChunkBytes, file_bytes - base)),
               '\0');
    scan.clear();
    scan.seekg(static_cast<std::streamoff>(base));
    scan.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    buf.resize(static_cast<std::size_t>(scan.gcount()));
    if (buf.size() < magic.size()) break;
    for (std::size_t pos = buf.find(magic); pos != std::string::npos; pos = buf.find(magic, pos + 1)) {
      if (++candidates > kMaxCandidates) return -1;
      if (ValidRecordAt(probe, base + pos, file_bytes, options))
        return static_cast<int64_t>(base + pos);
    }
    if (base + buf.size() >= file_bytes) break;
    base += buf.size() - (magic.size() - 1);  // a magic may straddle two chunks
  }
  return -1;
}

}  // namespace

const char* ToString(JournalRecovery::Status s) {
  switch (s) {
    case JournalRecovery::Status::kOk:
      return "ok";
    case JournalRecovery::Status::kTornTail:
      return "torn_tail";
    case JournalRecovery::Status::kCorrupt:
      return "corrupt";
  }
  return "unknown";
}

void JournalOptions::Validate() const {
  if (max_record_bytes < kScanPayloadHeaderBytes) {
    throw std::invalid_argument("JournalOptions.max_record_bytes must be at least " +
                                std::to_string(kScanPayloadHeaderBytes));
  }
}

JournalRecovery RecoverJournal(const std::string& path, const JournalOptions& options) {
  JournalRecovery kept;
  JournalRecovery r =
      RecoverJournal(path, options, [&](Scan&& scan) { kept.scans.push_back(std::move(scan)); });
  r.scans = std::move(kept.scans);
  return r;
}

JournalRecovery RecoverJournal(const std::string& path, const JournalOptions& options,
                               const ScanVisitor& visit) {
  options.Validate();
  JournalRecovery r;
  std::error_code ec;
  if (!fs::exists(path, ec)) return r;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw JournalError(path + ": cannot open the journal for reading");
  r.file_bytes = fs::file_size(path, ec);
  if (ec) throw JournalError(path + ": cannot read the journal's size: " + ec.message());

  // File header.
  char header[kJournalHeaderBytes];
  in.read(header, sizeof header);
  const std::size_t got = static_cast<std::size_t>(in.gcount());
  if (std::memcmp(header, kHeader, std::min<std::size_t>(got, 4)) != 0) {
    throw JournalError(path + ": not a roomex journal (bad file magic)");
  }
  if (got == kJournalHeaderBytes && std::memcmp(header, kHeader, kJournalHeaderBytes) != 0) {
    throw JournalError(path + ": unsupported journal version " +
                       std::to_string(static_cast<uint8_t>(header[4])));
  }
  if (got < kJournalHeaderBytes) {
    if (got == 0) return r;
    if (std::memcmp(header, kHeader, got) != 0) {
      throw JournalError(path + ": not a roomex journal (bad file header)");
    }
    r.status = JournalRecovery::Status::kTornTail;
    r.dropped_bytes = got;
    r.message = path + ": torn journal header (" + std::to_string(got) + " of " +
                std::to_string(kJournalHeaderBytes) + " bytes) dropped";
    return r;
  }
  r.valid_bytes = kJournalHeaderBytes;

  FrameDecoderOptions frame_options;
  frame_options.max_payload_bytes = options.max_record_bytes;
  FrameDecoder decoder(frame_options);
  std::string chunk(kReadChunkBytes, '\0');
  auto corrupt = [&](uint64_t offset, const std::string& why) {
    r.status = JournalRecovery::Status::kCorrupt;
    r.corrupt_record = r.records;
    r.corrupt_offset = offset;
    r.dropped_bytes = r.file_bytes - r.valid_bytes;
    r.message = path + ": record " + std::to_string(r.corrupt_record) + " at byte offset " +
                std::to_string(offset) + " is corrupt (" + why + "); recovered " +
                std::to_string(r.records) + " records, " + std::to_string(r.dropped_bytes) +
                " bytes from there on not read";
  };
  for (;;) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    const std::size_t n = static_cast<std::size_t>(in.gcount());
    if (n == 0) break;
    FrameDecoder::Result fed = decoder.Feed(std::string_view(chunk.data(), n));
    for (const Frame& f : fed.frames) {
      const uint64_t offset = r.valid_bytes;
      if (f.type != MessageType::kScan) {
        corrupt(offset, std::string("a ") + ToString(f.type) + " frame, not a scan");
        return r;
      }
      Scan scan;
      std::string why;
      if (DecodeScan(f.payload, &scan, &why) != PayloadStatus::kOk) {
        corrupt(offset, why);
        return r;
      }
      r.valid_bytes = offset + kFrameHeaderBytes + f.payload.size();
      ++r.records;
      visit(std::move(scan));
    }
    if (!fed.ok()) {
      corrupt(r.valid_bytes, std::string(ToString(fed.error)) + ": " + fed.message);
      return r;
    }
  }
  if (in.bad()) throw JournalError(path + ": read error");
  const FrameDecoder::Result end = decoder.Finish();
  if (!end.ok()) {
    // Only the last, incomplete record is a torn tail. A valid record further on means
    // the "incomplete" one is damaged (its length field, most likely): corruption, which
    // is never repaired by cutting acknowledged records away.
    const int64_t next = NextValidRecordAfter(path, r.valid_bytes, r.file_bytes, options);
    if (next >= 0) {
      corrupt(r.valid_bytes, "its length runs past the end of the file, but a valid record "
                             "follows at byte offset " + std::to_string(next));
      return r;
    }
    r.status = JournalRecovery::Status::kTornTail;
    r.dropped_bytes = r.file_bytes - r.valid_bytes;
    r.message = path + ": torn tail after record " + std::to_string(r.records) + ": " +
                end.message + ", " + std::to_string(r.dropped_bytes) + " bytes dropped";
  }
  return r;
}

Journal::Journal(const std::string& path, const JournalOptions& options, JournalRecovery* recovered)
    : path_(path), options_(options) {
  options_.Validate();
  JournalRecovery rec = options_.keep_recovered_scans
                            ? RecoverJournal(path, options_)
                            : RecoverJournal(path, options_, [](Scan&&) {});
  if (rec.status == JournalRecovery::Status::kCorrupt) {
    throw JournalError(rec.message + "; refusing to append to a damaged journal");
  }
  std::error_code ec;
  const bool existed = fs::exists(path, ec);
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw JournalError(path + ": cannot open the journal: " + Errno());
  auto fail = [&](const std::string& what) {
    const std::string msg = path + ": " + what + ": " + Errno();
    ::close(fd_);
    fd_ = -1;
    throw JournalError(msg);
  };
  if (rec.valid_bytes < kJournalHeaderBytes) {
    // New, empty or torn header: start the file afresh.
    if (::ftruncate(fd_, 0) != 0) fail("cannot truncate");
    if (::lseek(fd_, 0, SEEK_SET) < 0 || !WriteAll(fd_, std::string(kHeader, sizeof kHeader))) {
      fail("cannot write the journal header");
    }
    if (::fsync(fd_) != 0) fail("cannot sync");
    if (!existed) SyncDirectory(path);
    size_bytes_ = kJournalHeaderBytes;
  } else {
    if (rec.dropped_bytes > 0) {
      if (::ftruncate(fd_, static_cast<off_t>(rec.valid_bytes)) != 0)
        fail("cannot cut the torn tail");
      if (::fsync(fd_) != 0) fail("cannot sync");
    }
    size_bytes_ = rec.valid_bytes;
  }
  if (::lseek(fd_, static_cast<off_t>(size_bytes_), SEEK_SET) < 0) fail("cannot seek");
  records_ = rec.records;
  if (recovered) *recovered = std::move(rec);
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

void Journal::Append(const Scan& scan) {
  const std::string name = path_ + ": scan " + std::to_string(scan.id);
  const std::string payload = EncodeScan(scan);
  if (payload.size() > options_.max_record_bytes) {
    throw JournalError(name + ": " + std::to_string(payload.size()) +
                       " bytes exceed max_record_bytes " +
                       std::to_string(options_.max_record_bytes));
  }
  const std::string record = EncodeFrame(MessageType::kScan, payload);
  if (!WriteAll(fd_, record) || ::fdatasync(fd_) != 0) {
    const std::string why = Errno();
    // Cut back whatever part was written, so the journal ends on a record again.
    if (::ftruncate(fd_, static_cast<off_t>(size_bytes_)) == 0) ::fdatasync(fd_);
    ::lseek(fd_, static_cast<off_t>(size_bytes_), SEEK_SET);
    throw JournalError(name + ": cannot write the record: " + why);
  }
  size_bytes_ += record.size();
  ++records_;
}

}  // namespace roomex::io
