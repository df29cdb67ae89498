// Shared by the fuzz targets: the input bytes as a file that a reader can
// open (one temporary folder a process, in /dev/shm when there is one,
// reused for every input and removed at exit), the one failure a reader
// may show, and the CSV helpers on an exact-size copy.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <glog/logging.h>

#include "src/base/error.h"
#include "src/data/io/file_util.h"

namespace simucal {

namespace fuzz_internal {

// The temporary folder and the files written in it, removed at exit.
struct TempFiles {
  std::string dir;
  std::set<std::string> paths;

  TempFiles() {
    dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    dir += "/simucal-fuzz-XXXXXX";
    PCHECK(mkdtemp(&dir[0]) != nullptr) << "mkdtemp " << dir;
  }
  ~TempFiles() {
    for (const std::string& p : paths) std::remove(p.c_str());
    rmdir(dir.c_str());
  }
};

}  // namespace fuzz_internal

// Writes the bytes to NAME in the temporary folder; returns its path.
inline std::string WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  static fuzz_internal::TempFiles files;
  const std::string path = files.dir + "/" + name;
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  PCHECK(fd >= 0) << "open " << path;
  for (size_t done = 0; done < size;) {
    const ssize_t n = write(fd, data + done, size - done);
    PCHECK(n > 0) << "write " << path;
    done += static_cast<size_t>(n);
  }
  PCHECK(close(fd) == 0) << "close " << path;
  files.paths.insert(path);
  return path;
}

// Runs read(); an InputError is the expected rejection of bad input, any
// other exception escapes and aborts the run as a finding.
template <typename Read>
void ReadOrReject(Read read) {
  try {
    read();
  } catch (const InputError&) {
  }
}

// The CSV helpers of the readers on an exact-size heap copy of the bytes,
// where AddressSanitizer sees a read past the end (in the page slack of a
// mapped file it cannot).
inline void ScanCsv(const uint8_t* data, size_t size) {
  const std::unique_ptr<char[]> copy(new char[size]);
  std::copy(data, data + size, copy.get());
  CsvLines lines(std::string_view(copy.get(), size));
  std::string_view line;
  std::vector<std::string_view> fields;
  while (lines.Next(&line)) {
    SplitCsvLine(line, &fields);
    for (std::string_view f : fields) {
      double value;
      if (ParseNumber(f, &value) == NumberStatus::kOk) CHECK(std::isfinite(value));
    }
  }
}

}  // namespace simucal
