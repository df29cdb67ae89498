// A main for a fuzz target without libFuzzer: each argument is an input
// file, given to LLVMFuzzerTestOneInput in turn. The main build links every
// target with it against the uninstrumented readers and replays the seeds
// (ctest fuzz_seeds_*): the targets and their list of reader sources keep
// compiling and linking with gcc on every build, and the seeds keep
// passing the targets' checks.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    std::ifstream in(argv[i], std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "%s: cannot open\n", argv[i]);
      return 1;
    }
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
    std::printf("%s: %zu bytes passed\n", argv[i], bytes.size());
  }
  return 0;
}
