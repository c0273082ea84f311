// The viewer's files (publish/web/), compiled into the binary (embed_web.cmake) so that
// `ptm publish` works from any folder without the source tree.
#pragma once

#include <string_view>
#include <vector>

namespace ptm::publish {

struct WebAsset {
  std::string_view name;  // File name in publish/web/ (and in the site, where copied).
  std::string_view text;
};

const std::vector<WebAsset>& WebAssets();
// The asset named `name`; throws std::logic_error when the build embedded none (a bug).
std::string_view WebAssetText(std::string_view name);

}  // namespace ptm::publish
