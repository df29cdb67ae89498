// The binary cache of a parsed imu.csv[.gz] (issue 6): the samples as the
// reader returns them, so a refit of a large log skips the text parsing.
//
// File CACHE_DIR/imu-<16 hex digits>.bin: a 64-byte header (magic, format
// version, output kind, sample count, and the source's size, mtime and
// inode, which must all match, and the number k of thermometer columns),
// then t[n], v[n][6] (little-endian doubles as in memory), line[n] (int32)
// and, per thermometer, its n temperatures (doubles; gyro or the one, then
// accelerometer). The key hashes the source's absolute path.
// A cache that is missing, stale or unreadable is rebuilt; failing to write
// one only warns: the cache is never needed for a correct result.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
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
constexpr uint32_t kVersion = 2;  // 2: the thermometer columns

struct CacheHeader {
  char magic[8];
  uint32_t version;
  uint32_t kind;
  uint64_t samples;
  uint64_t source_bytes;
  int64_t source_mtime_ns;
  uint64_t source_inode;
  uint64_t thermometers;  // 0, 1 or 2 columns of temperatures after the lines
  uint64_t reserved;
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

// Opens cache when it is a complete cache made from the source want
// describes: its descriptor (the caller closes it) and sample count, or -1.
int OpenValid(const std::string& cache, const CacheHeader& want, size_t* samples, int* thermometers) {
  const int fd = ::open(cache.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  CacheHeader h;
  bool ok = ReadAll(fd, &h, sizeof(h)) && std::memcmp(h.magic, want.magic, sizeof(h.magic)) == 0 &&
            h.version == want.version && h.kind == want.kind && h.source_bytes == want.source_bytes &&
            h.source_mtime_ns == want.source_mtime_ns && h.source_inode == want.source_inode;
  struct stat st;
  const size_t n = ok ? static_cast<size_t>(h.samples) : 0;
  ok = ok && h.thermometers <= 2;
  const size_t k = ok ? static_cast<size_t>(h.thermometers) : 0;
  ok = ok && ::fstat(fd, &st) == 0 &&
       static_cast<uint64_t>(st.st_size) == sizeof(h) + n * ((7 + k) * sizeof(double) + sizeof(int32_t));
  if (!ok) {
    ::close(fd);
    return -1;
  }
  *samples = n;
  *thermometers = static_cast<int>(k);
  return fd;
}

bool TryRead(const std::string& cache, const CacheHeader& want, ImuLog* log) {
  size_t n = 0;
  int thermometers = 0;
  const int fd = OpenValid(cache, want, &n, &thermometers);
  if (fd < 0) return false;
  log->kind = static_cast<OutputKind>(want.kind);
  ReserveLarge(&log->t, n);
  ReserveLarge(&log->v, n);
  ReserveLarge(&log->line, n);
  log->t.resize(n);
  log->v.resize(n);
  log->line.resize(n);
  static_assert(sizeof(log->v[0]) == 6 * sizeof(double), "samples are packed");
  static_assert(sizeof(log->line[0]) == sizeof(int32_t), "lines are int32");
  if (thermometers > 0) log->temp_gyro_c.resize(n);
  if (thermometers > 1) log->temp_acc_c.resize(n);
  const bool ok = ReadAll(fd, log->t.data(), n * sizeof(double)) && ReadAll(fd, log->v.data(), n * 6 * sizeof(double)) &&
                  ReadAll(fd, log->line.data(), n * sizeof(int32_t)) &&
                  ReadAll(fd, log->temp_gyro_c.data(), log->temp_gyro_c.size() * sizeof(double)) &&
                  ReadAll(fd, log->temp_acc_c.data(), log->temp_acc_c.size() * sizeof(double));
  ::close(fd);
  if (!ok) *log = ImuLog();
  return ok;
}

// Reads exactly bytes at offset into p; false on a short read or error.
bool PreadAll(int fd, void* p, size_t bytes, uint64_t offset) {
  char* out = static_cast<char*>(p);
  while (bytes > 0) {
    const ssize_t n = ::pread(fd, out, bytes, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    out += n;
    offset += static_cast<uint64_t>(n);
    bytes -= static_cast<size_t>(n);
  }
  return true;
}

// Streams a valid cache (fd, n samples) to sink a block at a time: the
// three columns are read at their offsets. False when a read fails (the
// file changed under us): the caller then reads the text, which is only
// right if nothing was handed over yet, so a failure after the first block
// throws.
bool StreamCache(int fd, size_t n, const std::string& cache, const ImuBlockSink& sink) {
  ImuBlockBuffer block;
  const uint64_t t0 = sizeof(CacheHeader), v0 = t0 + n * sizeof(double), l0 = v0 + n * 6 * sizeof(double);
  for (size_t i = 0; i < n; i += ImuBlockBuffer::kCapacity) {
    const size_t m = std::min(ImuBlockBuffer::kCapacity, n - i);
    const bool ok = PreadAll(fd, block.t.data(), m * sizeof(double), t0 + i * sizeof(double)) &&
                    PreadAll(fd, block.v.data(), m * 6 * sizeof(double), v0 + i * 6 * sizeof(double)) &&
                    PreadAll(fd, block.line.data(), m * sizeof(int32_t), l0 + i * sizeof(int32_t));
    if (!ok && i == 0) return false;
    if (!ok) throw InputError(cache, 0, "cannot read the cache: it changed while read");
    block.size = m;
    if (!sink(block.View())) break;
  }
  return true;
}

CacheHeader WantedHeader(const struct stat& st, OutputKind kind) {
  CacheHeader want{};
  std::memcpy(want.magic, kMagic, sizeof(kMagic));
  want.version = kVersion;
  want.kind = static_cast<uint32_t>(kind);
  want.source_bytes = static_cast<uint64_t>(st.st_size);
  want.source_mtime_ns = static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  want.source_inode = static_cast<uint64_t>(st.st_ino);
  return want;
}

// Writes the cache to a temporary file and renames it; an error text, empty
// on success.
std::string TryWrite(const std::string& cache, CacheHeader h, const ImuLog& log) {
  h.samples = log.size();
  h.thermometers = log.temp_acc_c.empty() ? (log.temp_gyro_c.empty() ? 0 : 1) : 2;
  const std::string tmp = cache + ".tmp." + std::to_string(::getpid());
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) return std::strerror(errno);
  const size_t n = log.size();
  bool ok = std::fwrite(&h, sizeof(h), 1, f) == 1 && std::fwrite(log.t.data(), sizeof(double), n, f) == n &&
            std::fwrite(log.v.data(), 6 * sizeof(double), n, f) == n &&
            std::fwrite(log.line.data(), sizeof(int32_t), n, f) == n &&
            std::fwrite(log.temp_gyro_c.data(), sizeof(double), log.temp_gyro_c.size(), f) == log.temp_gyro_c.size() &&
            std::fwrite(log.temp_acc_c.data(), sizeof(double), log.temp_acc_c.size(), f) == log.temp_acc_c.size();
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
                        std::string* warning, int threads) {
  if (warning != nullptr) warning->clear();
  struct stat st;
  if (cache_dir.empty() || ::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
    return ReadImuCsv(path, kind, threads);  // the reader says what is wrong with path
  }
  const CacheHeader want = WantedHeader(st, kind);
  const std::string cache = ImuCachePath(cache_dir, path);
  ImuLog log;
  if (TryRead(cache, want, &log)) return log;
  log = ReadImuCsv(path, kind, threads);
  std::error_code ec;
  std::filesystem::create_directories(cache_dir, ec);
  const std::string why = ec ? ec.message() : TryWrite(cache, want, log);
  if (!why.empty() && warning != nullptr) *warning = "cannot write the cache " + cache + ": " + why;
  return log;
}

void StreamImuCsvCached(const std::string& path, OutputKind kind, const std::string& cache_dir,
                        const ImuBlockSink& sink, bool* from_cache) {
  if (from_cache != nullptr) *from_cache = false;
  struct stat st;
  if (!cache_dir.empty() && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
    const std::string cache = ImuCachePath(cache_dir, path);
    size_t n = 0;
    int thermometers = 0;  // after the three columns streamed: not read
    const int fd = OpenValid(cache, WantedHeader(st, kind), &n, &thermometers);
    if (fd >= 0) {
      bool done = false;
      try {
        done = StreamCache(fd, n, cache, sink);
      } catch (...) {
        ::close(fd);
        throw;
      }
      ::close(fd);
      if (done) {
        if (from_cache != nullptr) *from_cache = true;
        return;
      }
    }
  }
  StreamImuCsv(path, kind, sink);  // the reader says what is wrong with path
}

}  // namespace simucal
