// The binary cache of a parsed imu.csv[.gz] (issue 6): the samples as the
// reader returns them, so a refit of a large log skips the text parsing.
//
// File CACHE_DIR/imu-<16 hex digits>.bin: a 64-byte header (magic, format
// version, output kind, sample count, and the source's size, mtime and
// inode, which must all match), then t[n], v[n][6] (little-endian doubles as
// in memory) and line[n] (int32). The key hashes the source's absolute path.
// A cache that is missing, stale or unreadable is rebuilt; failing to write
// one only warns: the cache is never needed for a correct result.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "src/base/error.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"

namespace simucal {

namespace {

constexpr char kMagic[8] = {'S', 'M', 'C', 'L', 'I', 'M', 'U', '\0'};
constexpr uint32_t kVersion = 1;

struct CacheHeader {
  char magic[8];
  uint32_t version;
  uint32_t kind;
  uint64_t samples;
  uint64_t source_bytes;
  int64_t source_mtime_ns;
  uint64_t source_inode;
  uint64_t reserved[2];
};
static_assert(sizeof(CacheHeader) == 64, "the cache header is 64 bytes");

uint64_t Fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

// Reads exactly bytes into p; false on a short read or error.
bool ReadAll(int fd, void* p, size_t bytes) {
  char* out = static_cast<char*>(p);
  while (bytes > 0) {
    const ssize_t n = ::read(fd, out, bytes);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    out += n;
    bytes -= static_cast<size_t>(n);
  }
  return true;
}

bool TryRead(const std::string& cache, const CacheHeader& want, ImuLog* log) {
  const int fd = ::open(cache.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  CacheHeader h;
  bool ok = ReadAll(fd, &h, sizeof(h)) && std::memcmp(h.magic, want.magic, sizeof(h.magic)) == 0 &&
            h.version == want.version && h.kind == want.kind && h.source_bytes == want.source_bytes &&
            h.source_mtime_ns == want.source_mtime_ns && h.source_inode == want.source_inode;
  struct stat st;
  const size_t n = ok ? static_cast<size_t>(h.samples) : 0;
  ok = ok && ::fstat(fd, &st) == 0 &&
       static_cast<uint64_t>(st.st_size) == sizeof(h) + n * (7 * sizeof(double) + sizeof(int32_t));
  if (ok) {
    log->kind = static_cast<OutputKind>(h.kind);
    ReserveLarge(&log->t, n);
    ReserveLarge(&log->v, n);
    ReserveLarge(&log->line, n);
    log->t.resize(n);
    log->v.resize(n);
    log->line.resize(n);
    static_assert(sizeof(log->v[0]) == 6 * sizeof(double), "samples are packed");
    static_assert(sizeof(log->line[0]) == sizeof(int32_t), "lines are int32");
    ok = ReadAll(fd, log->t.data(), n * sizeof(double)) && ReadAll(fd, log->v.data(), n * 6 * sizeof(double)) &&
         ReadAll(fd, log->line.data(), n * sizeof(int32_t));
  }
  ::close(fd);
  if (!ok) *log = ImuLog();
  return ok;
}

// Writes the cache to a temporary file and renames it; an error text, empty
// on success.
std::string TryWrite(const std::string& cache, CacheHeader h, const ImuLog& log) {
  h.samples = log.size();
  const std::string tmp = cache + ".tmp." + std::to_string(::getpid());
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) return std::strerror(errno);
  const size_t n = log.size();
  bool ok = std::fwrite(&h, sizeof(h), 1, f) == 1 && std::fwrite(log.t.data(), sizeof(double), n, f) == n &&
            std::fwrite(log.v.data(), 6 * sizeof(double), n, f) == n &&
            std::fwrite(log.line.data(), sizeof(int32_t), n, f) == n;
  std::string why = ok ? "" : std::strerror(errno);
  if (std::fclose(f) != 0 && ok) why = std::strerror(errno);
  if (why.empty() && std::rename(tmp.c_str(), cache.c_str()) != 0) why = std::strerror(errno);
  if (!why.empty()) std::remove(tmp.c_str());
  return why;
}

}  // namespace

std::string ImuCachePath(const std::string& cache_dir, const std::string& source) {
  std::error_code ec;
  const std::string absolute = std::filesystem::absolute(source, ec).lexically_normal().string();
  char name[40];
  std::snprintf(name, sizeof(name), "imu-%016llx.bin",
                static_cast<unsigned long long>(Fnv1a(ec ? source : absolute)));
  return JoinPath(cache_dir, name);
}

ImuLog ReadImuCsvCached(const std::string& path, OutputKind kind, const std::string& cache_dir,
                        std::string* warning) {
  if (warning != nullptr) warning->clear();
  struct stat st;
  if (cache_dir.empty() || ::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
    return ReadImuCsv(path, kind);  // the reader says what is wrong with path
  }
  CacheHeader want{};
  std::memcpy(want.magic, kMagic, sizeof(kMagic));
  want.version = kVersion;
  want.kind = static_cast<uint32_t>(kind);
  want.source_bytes = static_cast<uint64_t>(st.st_size);
  want.source_mtime_ns = static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  want.source_inode = static_cast<uint64_t>(st.st_ino);
  const std::string cache = ImuCachePath(cache_dir, path);
  ImuLog log;
  if (TryRead(cache, want, &log)) return log;
  log = ReadImuCsv(path, kind);
  std::error_code ec;
  std::filesystem::create_directories(cache_dir, ec);
  const std::string why = ec ? ec.message() : TryWrite(cache, want, log);
  if (!why.empty() && warning != nullptr) *warning = "cannot write the cache " + cache + ": " + why;
  return log;
}

}  // namespace simucal
