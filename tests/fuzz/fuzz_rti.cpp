// libFuzzer harness: the CHI .rti (HSH) reader (model/rti_format.cpp).
#include <cmath>
#include <sstream>

#include "model/rti_format.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string source = "fuzz.rti";
  ptm::fuzz::Parse(source, [&] {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    const ptm::Model m = ptm::ReadRti(in, source, size);
    m.Validate(source);
    for (float v : m.coeffs)
      if (!std::isfinite(v)) ptm::fuzz::Violation("non-finite coefficient");
  });
  return 0;
}
