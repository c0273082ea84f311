// libFuzzer harness: the native model reader (model/model_io.cpp, OpenEXR underneath), through
// a file since OpenEXR reads paths. Also `ptm info`'s description of the same file.
#include <cmath>

#include "model/model_io.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (!ptm::fuzz::ExrAttributesFit(data, size)) return 0;
  const std::filesystem::path path = ptm::fuzz::WriteInput(data, size, ".exr");
  ptm::fuzz::Parse(path.string(), [&] {
    const ptm::Model m = ptm::ReadNativeModel(path);
    m.Validate(path.string());
    for (float v : m.coeffs)
      if (!std::isfinite(v)) ptm::fuzz::Violation("non-finite coefficient");
    for (float v : m.chroma)
      if (!std::isfinite(v)) ptm::fuzz::Violation("non-finite chroma");
  });
  ptm::fuzz::Parse(path.string(), [&] { ptm::DescribeFile(path); });
  return 0;
}
