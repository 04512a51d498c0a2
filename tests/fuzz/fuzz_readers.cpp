// libFuzzer harness on the file readers (make fuzz; clang only, not part of make test):
// every input is written to a file and read as a state, a pore network and an analysis
// file. A reader may refuse (erodem::Error: exit 3 or 4 in the tools); anything else (a
// crash, a sanitizer report, another exception, a hang) is a finding.
#include "core/error.hpp"
#include "io/analysis_io.hpp"
#include "io/porenet_io.hpp"
#include "io/state_io.hpp"
#include <cstdint>
#include <cstdio>
#include <string>
#include <unistd.h>

using namespace erodem;

namespace {
const std::string& scratch() {
  static const std::string p = "/tmp/erodem_fuzz_" + std::to_string(::getpid()) + ".h5";
  return p;
}

template <class F> void expect_refusal_or_success(F&& f) {
  try {
    f();
  } catch (const erodem::Error&) {
    // refused with a message and an exit code: what a reader must do with a bad file
  }
  // any other exception escapes: libFuzzer reports it as a crash (uncaught exception)
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FILE* f = std::fopen(scratch().c_str(), "wb");
  if (!f)
    return 0;
  // Most mutants of an erodem file fail its content checksum (the user block) before libhdf5
  // parses anything. To reach the HDF5 and validation paths too, every other input is also
  // written with its user block cleared, as a file from another program (no checksum) reads.
  static const std::uint8_t zeros[512] = {};
  const bool unstamped = size > 512 && (data[size - 1] & 1);
  if (unstamped) {
    std::fwrite(zeros, 1, 512, f);
    std::fwrite(data + 512, 1, size - 512, f);
  } else {
    std::fwrite(data, 1, size, f);
  }
  std::fclose(f);
  expect_refusal_or_success([] { (void)io::read_state_file(scratch()); });
  expect_refusal_or_success([] { (void)io::read_porenet_file(scratch()); });
  expect_refusal_or_success([] { (void)io::read_analysis_scalars(scratch()); });
  return 0;
}
