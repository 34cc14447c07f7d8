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
