// libFuzzer harness: the .lp light-position reader (capture/lp.cpp).
#include <cmath>
#include <sstream>

#include "capture/lp.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string source = "fuzz.lp";
  ptm::fuzz::Parse(source, [&] {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    for (const ptm::LpEntry& e : ptm::ReadLp(in, source)) {
      if (e.name.empty()) ptm::fuzz::Violation("empty image name");
      if (!e.direction.allFinite() || std::abs(e.direction.norm() - 1) > 1e-12)
        ptm::fuzz::Violation("light direction is not a finite unit vector");
      ptm::LpBasename(e.name);
    }
  });
  return 0;
}
