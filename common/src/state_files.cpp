#include "airs/state/files.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

namespace airs::state {

namespace fs = std::filesystem;

namespace {
std::string why(int err) { return std::strerror(err); }
}  // namespace

std::uint32_t crc32(ByteSpan bytes, std::uint32_t crc) {
  // zlib's length is a uInt (32 bits): feed it at most 1 GiB at a time.
  constexpr std::size_t kPiece = std::size_t{1} << 30;
  uLong c = crc;
  const std::uint8_t* p = bytes.data;
  for (std::size_t left = bytes.size; left > 0;) {
    const std::size_t n = std::min(left, kPiece);
    c = ::crc32(c, p, static_cast<uInt>(n));
    p += n;
    left -= n;
  }
  return static_cast<std::uint32_t>(c);
}

std::uint32_t crc32_of_file(const fs::path& path, std::uint64_t bytes) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw StateError(path.string() + ": cannot read (" + why(errno) + ")");
  std::vector<std::uint8_t> buf(std::size_t{1} << 20);
  std::uint32_t c = 0;
  std::uint64_t left = bytes;
  while (left > 0) {
    const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(left, buf.size()));
    const std::size_t got = std::fread(buf.data(), 1, want, f);
    c = crc32(ByteSpan(buf.data(), got), c);
    left -= got;
    if (got < want) break;
  }
  const bool err = std::ferror(f) != 0;
  std::fclose(f);
  if (err) throw StateError(path.string() + ": read error");
  if (left > 0) {
    throw StateError(path.string() + ": " + std::to_string(bytes - left) + " bytes, the checkpoint recorded " +
                     std::to_string(bytes) + " (truncated)");
  }
  return c;
}

std::string hex32(std::uint32_t v) {
  char buf[9];
  std::snprintf(buf, sizeof buf, "%08x", v);
  return buf;
}

std::uint32_t parse_hex32(const std::string& s, const std::string& what) {
  if (s.size() != 8 || s.find_first_not_of("0123456789abcdef") != std::string::npos) {
    throw StateError(what + ": expected 8 hex digits, got '" + s + "'");
  }
  return static_cast<std::uint32_t>(std::stoul(s, nullptr, 16));
}

void write_all(int fd, ByteSpan bytes, const std::string& what) {
  const std::uint8_t* p = bytes.data;
  std::size_t left = bytes.size;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, std::min<std::size_t>(left, std::size_t{1} << 30));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw StateError("cannot write " + what + ": " + why(n < 0 ? errno : ENOSPC));
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

void flush_or_throw(std::FILE* f, const fs::path& path) {
  errno = 0;
  if (std::fflush(f) != 0 || std::ferror(f) != 0) {
    throw StateError("cannot write " + path.string() + ": " + why(errno != 0 ? errno : EIO));
  }
}

AtomicFile::AtomicFile(fs::path path) : path_(std::move(path)), tmp_(path_.string() + ".tmp") {
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw StateError("cannot write " + path_.string() + ": " + why(errno));
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  if (fd_ >= 0) ::close(fd_);
  ::unlink(tmp_.c_str());
}

void AtomicFile::fail(const std::string& what) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(tmp_.c_str());
  throw StateError("cannot write " + path_.string() + ": " + what);
}

void AtomicFile::write(ByteSpan bytes) { write(bytes, crc32(bytes)); }

void AtomicFile::write(ByteSpan bytes, std::uint32_t crc_of_bytes) {
  if (fd_ < 0) throw StateError("cannot write " + path_.string() + ": already closed");
  try {
    write_all(fd_, bytes, path_.string());
  } catch (const StateError&) {
    ::close(fd_);
    fd_ = -1;
    ::unlink(tmp_.c_str());
    throw;
  }
  crc_ = static_cast<std::uint32_t>(crc32_combine64(crc_, crc_of_bytes, static_cast<z_off64_t>(bytes.size)));
  bytes_ += bytes.size;
}

void AtomicFile::sync() {
  if (synced_) return;
  if (::fsync(fd_) != 0) fail(why(errno));
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) fail(why(errno));
  synced_ = true;
}

void AtomicFile::commit() {
  sync();
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) fail(why(errno));
  committed_ = true;
  // The rename itself survives a crash once the directory is on disk.
  const fs::path dir = path_.has_parent_path() ? path_.parent_path() : fs::path(".");
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

void write_file_atomic(const fs::path& path, ByteSpan bytes) {
  AtomicFile f(path);
  f.write(bytes);
  f.commit();
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StateError(path.string() + ": cannot read (" + why(errno) + ")");
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw StateError(path.string() + ": read error");
  return s;
}

std::optional<DirLock> DirLock::try_lock(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw StateError(dir.string() + ": cannot open the directory (" + why(errno) + ")");
  while (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EINTR) continue;
    const int err = errno;
    ::close(fd);
    if (err == EWOULDBLOCK) return std::nullopt;
    throw StateError(dir.string() + ": cannot lock (" + why(err) + ")");
  }
  return DirLock(fd);
}

DirLock& DirLock::operator=(DirLock&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

DirLock::~DirLock() {
  if (fd_ >= 0) ::close(fd_);
}

void DirLock::inherit(bool yes) {
  if (fd_ < 0) return;
  const int flags = ::fcntl(fd_, F_GETFD);
  if (flags >= 0) ::fcntl(fd_, F_SETFD, yes ? (flags & ~FD_CLOEXEC) : (flags | FD_CLOEXEC));
}

}  // namespace airs::state
