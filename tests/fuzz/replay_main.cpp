// SPDX-License-Identifier: BSD-3-Clause
// A plain main for a fuzz target's harness (the presets other than fuzz): runs every file named on the
// command line, or every file in a named directory, through LLVMFuzzerTestOneInput once. A broken invariant
// aborts (the harness's FUZZ_CHECK), as does any sanitizer report of the preset; exit 1 when no input ran.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_support.hpp"

int main(int argc, char** argv) {
  std::vector<std::filesystem::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path p(argv[i]);
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::directory_iterator(p)) {
        if (e.is_regular_file()) files.push_back(e.path());
      }
    } else {
      files.push_back(p);
    }
  }
  std::sort(files.begin(), files.end());
  for (const std::filesystem::path& p : files) {
    std::ifstream in(p, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "replay: cannot read %s\n", p.c_str());
      return 1;
    }
    std::ostringstream os;  // (not istreambuf_iterator: GCC 12 -O3 warns falsely of a null dereference there)
    os << in.rdbuf();
    const std::string bytes = os.str();
    (void)LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::printf("replay: %zu inputs, no invariant broken\n", files.size());
  return files.empty() ? 1 : 0;
}
