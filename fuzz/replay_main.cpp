// fuzz/replay_main.cpp — main() for the harnesses in builds without libFuzzer (gcc, the asan
// preset, the plain test build): runs LLVMFuzzerTestOneInput once on the empty input and once on
// every file named on the command line or found (non-recursively) in a directory named there.
// ctest runs each harness over its committed corpus this way: the seeds and every crash ever
// found (saved to the corpus after the fix) stay regression tests under every compiler.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {
int run_file(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) {
    std::fprintf(stderr, "cannot read %s\n", p.c_str());
    return 1;
  }
  const std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  LLVMFuzzerTestOneInput(nullptr, 0);
  std::size_t n = 1;
  int bad = 0;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path p(argv[i]);
    if (std::filesystem::is_directory(p)) {
      std::vector<std::filesystem::path> files;
      for (const auto& e : std::filesystem::directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path());
      std::sort(files.begin(), files.end());
      for (const auto& f : files) bad += run_file(f), ++n;
    } else {
      bad += run_file(p), ++n;
    }
  }
  std::printf("%s: %zu inputs replayed, all properties held\n", argv[0], n);
  return bad ? 1 : 0;
}
