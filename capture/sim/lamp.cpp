#include "capture/sim/lamp.h"

#include "capture/sim/random.h"

namespace ptm::sim {
namespace {
constexpr uint64_t kFlashStream = 0x666C617368ull;  // "flash"
}  // namespace

// ln p ~ N(-s^2 / 2, s^2) with s^2 = ln(1 + sigma^2): E[p] = 1 and std(p) = sigma exactly.
double FlashPower(const Scene& scene, size_t image_index) {
  if (!scene.flash || scene.flash->power_sigma == 0) return 1;
  const double sigma = scene.flash->power_sigma;
  const double s2 = std::log1p(sigma * sigma);
  GaussianStream gauss(Hash(scene.seed, kFlashStream, image_index));
  return std::exp(std::sqrt(s2) * gauss.Next() - s2 / 2);
}

}  // namespace ptm::sim
