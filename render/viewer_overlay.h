// The viewer's light widget: a disc in the window's bottom-left corner (the hemisphere seen
// from above, as in RTIViewer) with a dot at the light's (lu, lv). Needs a current context.
#pragma once

#include <Eigen/Core>

namespace ptm {

class LightOverlay {
 public:
  LightOverlay();  // Compiles its program; throws GlError.
  ~LightOverlay();
  LightOverlay(const LightOverlay&) = delete;
  LightOverlay& operator=(const LightOverlay&) = delete;
  // Draws over the bound framebuffer of framebuffer_width x framebuffer_height pixels.
  void Draw(int framebuffer_width, int framebuffer_height, const Eigen::Vector3d& light);

  static constexpr int kSizePx = 112;   // Widget diameter in framebuffer pixels, at most;
  static constexpr int kMarginPx = 12;  // from the window's left and bottom edges.
  // The diameter drawn in such a framebuffer: kSizePx, or a third of a small window's side;
  // 0 (not drawn) when that leaves under 24 pixels.
  static int DiameterFor(int framebuffer_width, int framebuffer_height);

 private:
  unsigned program_ = 0;
  unsigned vao_ = 0;
};

}  // namespace ptm
