// Atomic file commits: a reader never sees half a file, and a failed write leaves no
// partial file behind. The one place in the project that writes files this way.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>

namespace roomex::io {

// kDurable syncs the file and its folder (it survives a power cut); kNoSync only renames
// (a reader still never sees half a file and a failed write still leaves the old one),
// for scratch files that a new session starts without.
enum class FileSync { kDurable, kNoSync };

// Writes `text` to `path` through a temporary file beside it, synced and renamed into
// place, then syncs the folder. Throws std::runtime_error naming `path` and the OS error
// (e.g. "out/report.json: write failed: No space left on device"); the temporary file is
// removed on every failure.
void WriteFileAtomic(const std::string& path, const std::string& text,
                     FileSync sync = FileSync::kDurable);

// The same for a writer that streams into an std::ostream (a large model export): `write`
// fills the stream; nothing is held in memory beyond the stream's buffer.
void WriteFileAtomicStream(const std::string& path,
                           const std::function<void(std::ostream&)>& write);

// Syncs the finished temporary file `tmp`, renames it to `path` and syncs the folder.
// On failure `tmp` is removed and the error names `path`.
void CommitFileAtomic(const std::string& tmp, const std::string& path,
                      FileSync sync = FileSync::kDurable);

// The temporary name used for `path`: unique to this process and call.
std::string TemporaryPathFor(const std::string& path);

}  // namespace roomex::io
