// libFuzzer harness: the capture manifest reader (capture/manifest.cpp). Whatever it accepts
// must write back and read again: the manifest is how every stage hands on its result.
#include <cmath>

#include "capture/manifest.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = ptm::fuzz::WriteInput(data, size, ".json");
  ptm::fuzz::Parse(path.string(), [&] {
    const ptm::Capture c = ptm::ReadCapture(path);
    if (c.images.empty()) ptm::fuzz::Violation("a manifest without images");
    ptm::fuzz::Parse(path.string(), [&] { c.LightsInObject(path.string()); });
    const std::filesystem::path again = ptm::fuzz::WorkDir() / "again.json";
    ptm::WriteCapture(again, c);
    try {
      const ptm::Capture back = ptm::ReadCapture(again);
      if (back.images.size() != c.images.size())
        ptm::fuzz::Violation("images lost in a round trip");
    } catch (const ptm::Error& e) {
      std::fprintf(stderr, "%s\n", e.what());
      ptm::fuzz::Violation("an accepted manifest does not read back after writing");
    }
  });
  return 0;
}
