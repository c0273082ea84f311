// libFuzzer harness: the simulator's scene reader (capture/sim/scene_read.cpp,
// scene_effects.cpp, json.cpp), in memory.
#include "capture/sim/scene.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string source = "fuzz-scene.json";
  ptm::fuzz::Parse(source, [&] {
    const ptm::sim::Scene scene =
        ptm::sim::ParseScene(std::string(reinterpret_cast<const char*>(data), size), source);
    if (scene.width < 1 || scene.height < 1) ptm::fuzz::Violation("a scene without pixels");
    if (scene.lights.Count() < 1) ptm::fuzz::Violation("a scene without lights");
    scene.Effects();
  });
  return 0;
}
