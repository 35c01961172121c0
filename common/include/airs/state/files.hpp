// Run state on disk, the low level: the one CRC-32 of the project (zlib's, of
// any length), whole-or-nothing file writes that name the file and the errno
// when they fail (ENOSPC included) and leave no temporary file behind, and the
// lock that keeps a second launcher out of a run directory.
//
// Everything here throws StateError, whose what() is one line naming the
// file. No DDS, no LibTorch; functions are thread-compatible (no shared state).
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace airs::state {

// A file of run state that is missing, unreadable, unwritable or corrupt.
class StateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Read-only bytes: a pointer and a length (C++17 has no std::span).
struct ByteSpan {
  ByteSpan(const void* d, std::size_t n) : data(static_cast<const std::uint8_t*>(d)), size(n) {}
  ByteSpan(const std::string& s) : ByteSpan(s.data(), s.size()) {}            // NOLINT: implicit on purpose
  ByteSpan(const std::vector<std::uint8_t>& v) : ByteSpan(v.data(), v.size()) {}  // NOLINT
  const std::uint8_t* data;
  std::size_t size;
};

// CRC-32 (zlib, ISO-HDLC polynomial) of `bytes`, continuing from `crc` (0
// starts a new one): crc32(b, crc32(a)) == crc32(a + b). Any length, also
// beyond 4 GiB (zlib takes 32-bit lengths; this feeds it in pieces).
std::uint32_t crc32(ByteSpan bytes, std::uint32_t crc = 0);

// CRC-32 of the first `bytes` bytes of `path`. Throws StateError when the
// file cannot be read or is shorter.
std::uint32_t crc32_of_file(const std::filesystem::path& path, std::uint64_t bytes);

// 8 lower-case hex digits, and back (throws StateError naming `what`).
std::string hex32(std::uint32_t v);
std::uint32_t parse_hex32(const std::string& s, const std::string& what);

// All of `bytes` to `fd` (short writes and EINTR retried). Throws StateError
// "cannot write WHAT: <strerror>" (e.g. "No space left on device").
void write_all(int fd, ByteSpan bytes, const std::string& what);

// fflush + ferror of a stdio stream that appends run state (metrics rows).
// Throws StateError "cannot write PATH: <strerror>".
void flush_or_throw(std::FILE* f, const std::filesystem::path& path);

// A file written whole or not at all: bytes go to PATH.tmp; commit() fsyncs
// it, renames it over PATH and fsyncs the directory. Until commit() PATH is
// untouched; on any failure, and when destroyed uncommitted, PATH.tmp is
// removed. Tracks the size and CRC-32 of what was written.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);  // creates PATH.tmp; throws StateError
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(ByteSpan bytes);
  // The same, for bytes whose CRC-32 the caller has computed already (a
  // checkpoint's payload: not read a second time).
  void write(ByteSpan bytes, std::uint32_t crc_of_bytes);
  // fsync and close PATH.tmp (where a full disk shows at the latest). Called
  // by commit(); call it on several files first to rename them together.
  void sync();
  void commit();
  std::uint64_t bytes() const { return bytes_; }
  std::uint32_t crc() const { return crc_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  [[noreturn]] void fail(const std::string& what);
  std::filesystem::path path_, tmp_;
  int fd_ = -1;
  bool synced_ = false, committed_ = false;
  std::uint64_t bytes_ = 0;
  std::uint32_t crc_ = 0;
};

// AtomicFile in one call.
void write_file_atomic(const std::filesystem::path& path, ByteSpan bytes);

// The whole file (throws StateError naming it).
std::string read_file(const std::filesystem::path& path);

// An exclusive flock() on a directory, held while this object (or a child
// process that inherited its descriptor) lives. Nothing is written: the
// directory stays byte-identical.
class DirLock {
 public:
  // nullopt when another process holds the lock; throws StateError when the
  // directory cannot be opened.
  static std::optional<DirLock> try_lock(const std::filesystem::path& dir);
  DirLock(DirLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  DirLock& operator=(DirLock&& o) noexcept;
  ~DirLock();
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;
  // Keep the lock across exec (child processes hold it too) or not.
  void inherit(bool yes);

 private:
  explicit DirLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace airs::state
