#include "src/data/io/file_util.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>

#include <fast_float/fast_float.h>
#include <glog/logging.h>

#include "src/base/error.h"

namespace simucal {

namespace {

constexpr size_t kChunkBytes = size_t{1} << 20;
constexpr size_t kStreamBytes = size_t{4} << 20;  // StreamedLines' buffer

std::string ErrnoText() { return std::strerror(errno); }

// The decompressed size of a gzip file from its trailer (ISIZE, the size
// mod 2^32), capped by a generous ratio; only a hint to size the buffer.
size_t GzipSizeHint(int fd, size_t file_bytes) {
  unsigned char head[2], tail[4];
  if (file_bytes < 18 || ::pread(fd, head, 2, 0) != 2 || head[0] != 0x1f || head[1] != 0x8b ||
      ::pread(fd, tail, 4, static_cast<off_t>(file_bytes - 4)) != 4) {
    return 0;
  }
  const size_t isize = tail[0] | tail[1] << 8 | tail[2] << 16 | size_t{tail[3]} << 24;
  return std::min(isize, 64 * file_bytes);
}

// Opens path for reading; throws unless it is a regular file.
int OpenRegular(const std::string& path, struct stat* st) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path, 0, "cannot read: " + ErrnoText());
  std::string why;
  if (::fstat(fd, st) != 0) {
    why = ErrnoText();
  } else if (!S_ISREG(st->st_mode)) {
    why = "not a regular file";
  }
  if (!why.empty()) {
    ::close(fd);
    throw InputError(path, 0, "cannot read: " + why);
  }
  return fd;
}

// zlib's error text without the name it gives a descriptor ("<fd:3>: ").
std::string GzipErrorText(gzFile gz, int* err) {
  std::string why = gzerror(gz, err);
  if (why.rfind("<fd:", 0) == 0 && why.find(": ") != std::string::npos) why.erase(0, why.find(": ") + 2);
  return why;
}

// The message for a gzip stream that failed after line `last_line` (the
// last complete line of text it gave).
std::string GzipFailure(const std::string& why, long last_line) {
  const bool truncated = why.find("unexpected end of file") != std::string::npos;
  return std::string(truncated ? "truncated gzip file: the compressed data ends unexpectedly"
                               : "corrupt gzip file (" + why + ")") +
         " after line " + std::to_string(last_line) + ", the last complete line read" +
         (truncated ? " (the file was cut short: an interrupted copy or download?)" : "");
}

std::string ReadGzip(const std::string& path) {
  struct stat st;
  const int fd = OpenRegular(path, &st);
  std::string data;
  // + 1: the end shows without growing the buffer.
  data.resize(GzipSizeHint(fd, static_cast<size_t>(st.st_size)) + 1);
  gzFile gz = gzdopen(fd, "rb");
  if (gz == nullptr) {
    ::close(fd);
    throw InputError(path, 0, "cannot read: out of memory");
  }
  gzbuffer(gz, 1 << 18);
  size_t done = 0;
  for (;;) {
    if (done == data.size()) data.resize(std::max(2 * data.size(), kChunkBytes));
    const size_t room = std::min(data.size() - done, size_t{1} << 30);
    const int n = gzread(gz, &data[done], static_cast<unsigned>(room));
    if (n <= 0) break;
    done += static_cast<size_t>(n);
  }
  int err = Z_OK;
  const std::string why = GzipErrorText(gz, &err);
  gzclose_r(gz);
  if (err != Z_OK && err != Z_STREAM_END) {
    const void* nl = ::memrchr(data.data(), '\n', done);
    const size_t complete = nl == nullptr ? 0 : static_cast<size_t>(static_cast<const char*>(nl) - data.data()) + 1;
    throw InputError(path, 0, GzipFailure(why, std::count(data.data(), data.data() + complete, '\n')));
  }
  data.resize(done);
  return data;
}

}  // namespace

bool EndsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

bool PathExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

bool IsDirectory(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

std::string JoinPath(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  if (dir.back() == '/') return dir + name;
  return dir + "/" + name;
}

std::string PathFrom(const std::string& dir, const std::string& path) {
  return !path.empty() && path[0] == '/' ? path : JoinPath(dir, path);
}

bool SameFileBytes(const std::string& a, const std::string& b) {
  struct Opened {  // closes its descriptor however the comparison ends
    explicit Opened(const std::string& path) : fd(OpenRegular(path, &st)) {}
    ~Opened() { ::close(fd); }
    struct stat st;
    int fd;
  };
  const Opened fa(a), fb(b);
  if (fa.st.st_size != fb.st.st_size) return false;
  constexpr size_t kPiece = 1 << 20;
  std::string pa(kPiece, '\0'), pb(kPiece, '\0');
  for (off_t offset = 0; offset < fa.st.st_size;) {
    const ssize_t na = ::pread(fa.fd, pa.data(), kPiece, offset);
    const ssize_t nb = ::pread(fb.fd, pb.data(), kPiece, offset);
    if (na <= 0 || nb != na) {
      throw InputError(na <= 0 ? a : b, 0, "cannot read: " + (errno ? ErrnoText() : std::string("short read")));
    }
    if (std::memcmp(pa.data(), pb.data(), static_cast<size_t>(na)) != 0) return false;
    offset += na;
  }
  return true;
}

FileContents::FileContents(const std::string& path) {
  if (EndsWith(path, ".gz")) {
    data_ = ReadGzip(path);
    view_ = data_;
    return;
  }
  struct stat st;
  const int fd = OpenRegular(path, &st);
  if (st.st_size > 0) {
    // MAP_POPULATE maps the whole file at once instead of a fault a page.
    map_bytes_ = static_cast<size_t>(st.st_size);
    map_ = ::mmap(nullptr, map_bytes_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
  }
  const std::string why = map_ == MAP_FAILED ? ErrnoText() : "";
  ::close(fd);
  if (map_ == MAP_FAILED) {
    map_ = nullptr;
    throw InputError(path, 0, "cannot read: " + why);
  }
  if (map_ != nullptr) view_ = std::string_view(static_cast<const char*>(map_), map_bytes_);
}

FileContents::~FileContents() {
  if (map_ != nullptr) ::munmap(map_, map_bytes_);
}

void WriteFileAtomic(const std::string& path, std::string_view content) {
  AtomicFileWriter writer(path);
  writer.Append(content);
  writer.Commit();
}

AtomicFileWriter::AtomicFileWriter(const std::string& path)
    : path_(path), tmp_(path + ".tmp." + std::to_string(::getpid())), gzip_(EndsWith(path, ".gz")) {
  // zlib's gzip header carries no name and mtime 0: identical content gives
  // identical bytes. Level 1: five times faster than 6 on sample logs, for
  // 13 % more bytes.
  file_ = gzip_ ? static_cast<void*>(gzopen(tmp_.c_str(), "wb1")) : static_cast<void*>(std::fopen(tmp_.c_str(), "wb"));
  if (file_ == nullptr) throw InputError(path_, 0, "cannot write: " + ErrnoText());
}

AtomicFileWriter::~AtomicFileWriter() {
  if (file_ == nullptr) return;
  if (gzip_) {
    gzclose_w(static_cast<gzFile>(file_));
  } else {
    std::fclose(static_cast<FILE*>(file_));
  }
  std::remove(tmp_.c_str());
}

void AtomicFileWriter::Fail(const std::string& why) {
  if (file_ != nullptr) {
    if (gzip_) {
      gzclose_w(static_cast<gzFile>(file_));
    } else {
      std::fclose(static_cast<FILE*>(file_));
    }
    file_ = nullptr;
  }
  std::remove(tmp_.c_str());
  throw InputError(path_, 0, "cannot write: " + why);
}

void AtomicFileWriter::Append(std::string_view content) {
  CHECK(file_ != nullptr) << "Append after Commit";
  if (!gzip_) {
    if (std::fwrite(content.data(), 1, content.size(), static_cast<FILE*>(file_)) != content.size()) {
      Fail(ErrnoText());
    }
    return;
  }
  gzFile gz = static_cast<gzFile>(file_);
  size_t done = 0;
  while (done < content.size()) {
    const unsigned n = static_cast<unsigned>(std::min(content.size() - done, kChunkBytes));
    if (gzwrite(gz, content.data() + done, n) != static_cast<int>(n)) {
      int err = Z_OK;
      Fail(gzerror(gz, &err));
    }
    done += n;
  }
}

void AtomicFileWriter::Commit() {
  CHECK(file_ != nullptr) << "Commit twice";
  void* f = file_;
  file_ = nullptr;
  const bool closed = gzip_ ? gzclose_w(static_cast<gzFile>(f)) == Z_OK : std::fclose(static_cast<FILE*>(f)) == 0;
  std::string why = closed ? "" : (gzip_ ? "gzip close failed: " : "") + ErrnoText();
  if (why.empty() && std::rename(tmp_.c_str(), path_.c_str()) != 0) why = ErrnoText();
  if (!why.empty()) Fail(why);
}

NumberStatus ParseNumber(std::string_view text, double* value) {
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (text.size() > 1 && text[0] == '+' &&
      (std::isdigit(static_cast<unsigned char>(text[1])) || text[1] == '.')) {
    ++begin;
  }
  // fast_float first (faster than libstdc++'s from_chars, and rounding the
  // same, both exactly); text it reads as zero or not finite, or does not
  // read whole, gets the standard parser's verdict (fast_float 3 turns
  // values beyond a double's range into 0 or inf, from_chars says so).
  const fast_float::from_chars_result f = fast_float::from_chars(begin, end, *value);
  if (f.ec == std::errc() && f.ptr == end && std::isfinite(*value) && *value != 0.0) return NumberStatus::kOk;
  const std::from_chars_result r = std::from_chars(begin, end, *value);
  if (r.ptr != end || r.ec == std::errc::invalid_argument) return NumberStatus::kNotANumber;
  if (r.ec == std::errc::result_out_of_range) return NumberStatus::kOutOfRange;
  if (!std::isfinite(*value)) return NumberStatus::kNotFinite;
  return NumberStatus::kOk;
}

std::string DescribeNumberError(std::string_view text, NumberStatus status) {
  if (text.empty()) return "empty field, expected a number";
  constexpr size_t kMaxShown = 40;
  std::string shown(text.substr(0, kMaxShown));
  if (text.size() > kMaxShown) shown += "...";
  shown = "'" + shown + "'";
  switch (status) {
    case NumberStatus::kNotFinite:
      return shown + " is not a finite number";
    case NumberStatus::kOutOfRange:
      return shown + " is out of the range of a double";
    case NumberStatus::kNotANumber:
    case NumberStatus::kOk:
      break;
  }
  return shown + " is not a number";
}

std::string_view TrimBlanks(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t')) --e;
  return s.substr(b, e - b);
}

void SplitCsvLine(std::string_view line, std::vector<std::string_view>* fields) {
  fields->clear();
  const char* p = line.data();
  const char* end = p + line.size();
  for (;;) {
    const char* comma = static_cast<const char*>(std::memchr(p, ',', end - p));
    const char* stop = comma != nullptr ? comma : end;
    fields->push_back(TrimBlanks(std::string_view(p, stop - p)));
    if (comma == nullptr) return;
    p = comma + 1;
  }
}

void SplitCsvRow(std::string_view line, size_t num_fields, const std::string& path, int line_number,
                 int header_line, std::vector<std::string_view>* fields) {
  SplitCsvLine(line, fields);
  if (fields->size() == num_fields) return;
  throw InputError(path, line_number,
                   "expected " + std::to_string(num_fields) + " fields as in the header (line " +
                       std::to_string(header_line) + "), found " + std::to_string(fields->size()) +
                       (fields->size() < num_fields ? " (truncated line?)" : ""));
}

CsvLines::CsvLines(std::string_view text, bool skip_bom) : text_(text) {
  if (skip_bom && text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
}

StreamedLines::StreamedLines(const std::string& path) : path_(path), buffer_(kStreamBytes) {
  struct stat st;
  fd_ = OpenRegular(path, &st);
  const size_t file_bytes = static_cast<size_t>(st.st_size);
  if (EndsWith(path, ".gz")) {
    size_hint_ = GzipSizeHint(fd_, file_bytes);
    gzFile gz = gzdopen(fd_, "rb");
    if (gz == nullptr) {
      ::close(fd_);
      throw InputError(path, 0, "cannot read: out of memory");
    }
    fd_ = -1;  // owned by gz now
    gzbuffer(gz, 1 << 18);
    gz_ = gz;
  } else {
    size_hint_ = file_bytes;
    ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
  }
}

StreamedLines::~StreamedLines() {
  if (gz_ != nullptr) gzclose_r(static_cast<gzFile>(gz_));
  if (fd_ >= 0) ::close(fd_);
}

bool StreamedLines::Refill() {
  if (at_end_) {
    // The complete lines before a gzip failure are handed over first.
    if (!gzip_error_.empty()) throw InputError(path_, 0, GzipFailure(gzip_error_, line_number()));
    return false;
  }
  // Keep the partial line after the last line end; grow the buffer when a
  // single line fills it.
  const size_t consumed = filled_ - kept_;
  std::memmove(buffer_.data(), buffer_.data() + consumed, kept_);
  filled_ = kept_;
  if (filled_ == buffer_.size()) buffer_.resize(2 * buffer_.size());
  while (filled_ < buffer_.size()) {
    const size_t room = buffer_.size() - filled_;
    long n;
    if (gz_ != nullptr) {
      n = gzread(static_cast<gzFile>(gz_), buffer_.data() + filled_, static_cast<unsigned>(room));
      if (n < 0) {
        int err = Z_OK;
        gzip_error_ = GzipErrorText(static_cast<gzFile>(gz_), &err);
        at_end_ = true;
        break;
      }
    } else {
      n = ::read(fd_, buffer_.data() + filled_, room);
      if (n < 0) {
        if (errno == EINTR) continue;
        throw InputError(path_, 0, "cannot read: " + ErrnoText());
      }
    }
    if (n == 0) {
      at_end_ = true;
      break;
    }
    filled_ += static_cast<size_t>(n);
  }
  if (gz_ != nullptr && at_end_ && gzip_error_.empty()) {
    int err = Z_OK;
    const std::string why = GzipErrorText(static_cast<gzFile>(gz_), &err);
    if (err != Z_OK && err != Z_STREAM_END) gzip_error_ = why;
  }
  // Hand over the complete lines; at the end of the file, everything, but
  // never the cut-off last line of a failed gzip stream.
  size_t complete = filled_;
  if (!at_end_ || !gzip_error_.empty()) {
    const void* nl = ::memrchr(buffer_.data(), '\n', filled_);
    complete = nl == nullptr ? 0 : static_cast<size_t>(static_cast<const char*>(nl) - buffer_.data()) + 1;
  }
  kept_ = filled_ - complete;
  base_line_ += lines_.line_number();
  lines_ = CsvLines(std::string_view(buffer_.data(), complete), first_);
  if (first_ && filled_ > 0) {
    first_lines_per_byte_ =
        static_cast<double>(std::count(buffer_.data(), buffer_.data() + filled_, '\n')) / filled_;
  }
  first_ = false;
  return true;
}

bool StreamedLines::Next(std::string_view* line) {
  while (!lines_.Next(line)) {
    if (!Refill()) return false;
  }
  return true;
}

bool CsvLines::Next(std::string_view* line) {
  while (pos_ < text_.size()) {
    const char* begin = text_.data() + pos_;
    const char* nl = static_cast<const char*>(std::memchr(begin, '\n', text_.size() - pos_));
    const size_t len = nl != nullptr ? static_cast<size_t>(nl - begin) : text_.size() - pos_;
    pos_ += len + 1;
    ++line_number_;
    std::string_view l(begin, len);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    size_t first = 0;
    while (first < l.size() && (l[first] == ' ' || l[first] == '\t')) ++first;
    if (first == l.size() || l[first] == '#') continue;
    *line = l;
    return true;
  }
  return false;
}

namespace {

// to_chars into out; 512 bytes hold any double in fixed notation (1e308
// has 309 digits) with the decimals the writers ask for.
void AppendChars(std::string* out, double v, std::chars_format format, int precision) {
  char buf[512];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof(buf), v, format, precision);
  CHECK(r.ec == std::errc()) << "cannot format " << v;
  out->append(buf, r.ptr);
}

}  // namespace

void AppendFixed(std::string* out, double v, int decimals) {
  AppendChars(out, v, std::chars_format::fixed, decimals);
}

void AppendGeneral(std::string* out, double v, int significant_digits) {
  AppendChars(out, v, std::chars_format::general, significant_digits);
}

std::string FormatFixed(double v, int decimals) {
  std::string s;
  AppendFixed(&s, v, decimals);
  return s;
}

std::string FormatGeneral(double v, int significant_digits) {
  std::string s;
  AppendGeneral(&s, v, significant_digits);
  return s;
}

}  // namespace simucal
