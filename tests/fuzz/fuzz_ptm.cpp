// libFuzzer harness: the HP PTM reader (model/ptm_reader.cpp, model/ptm_jpeg.cpp), every variant.
#include <cmath>
#include <sstream>

#include "model/ptm_format.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string source = "fuzz.ptm";
  ptm::fuzz::Parse(source, [&] {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    const ptm::Model m = ptm::ReadPtm(in, source, size);
    m.Validate(source);
    for (float v : m.coeffs)
      if (!std::isfinite(v)) ptm::fuzz::Violation("non-finite coefficient");
    for (float v : m.chroma)
      if (!std::isfinite(v)) ptm::fuzz::Violation("non-finite chroma");
  });
  return 0;
}
