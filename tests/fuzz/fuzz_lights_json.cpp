// libFuzzer harness: the lights stage's lights.json reader (lights/lights_io.cpp).
#include "lights/lights_io.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = ptm::fuzz::WriteInput(data, size, ".json");
  ptm::fuzz::Parse(path.string(), [&] { ptm::ReadLightsJson(path); });
  return 0;
}
