#include "publish/site.h"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/base/progress.h"
#include "publish/planes.h"
#include "publish/web_assets.h"

namespace ptm::publish {
namespace fs = std::filesystem;
namespace {

constexpr const char* kTempMarker = ".publishing-";

// Refuses an existing non-empty `out` unless forced, and anything there that is not a folder.
void CheckOutputFolder(const fs::path& out, bool force) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(out, ec);
  if (!fs::exists(status)) return;
  if (!fs::is_directory(status)) throw InputError(out.string(), "exists and is not a folder");
  if (!fs::is_empty(out, ec) && !force)
    throw InputError(out.string(), "exists and is not empty; give --force to replace it");
}

// The site under construction: a hidden folder beside `out`, removed unless committed. Stale
// ones of processes that died (an interrupt, a kill) are removed when the next one starts.
class TempFolder {
 public:
  explicit TempFolder(const fs::path& out) : out_(out) {
    const fs::path parent = out.parent_path().empty() ? fs::path(".") : out.parent_path();
    EnsureDirectory(parent);
    std::string prefix(1, '.');  // Built in steps: GCC 12's -Wrestrict misfires on "." + string.
    prefix.append(out.filename().string()).append(kTempMarker);
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(parent, ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind(prefix, 0) != 0) continue;
      const long pid = std::atol(name.c_str() + prefix.size());
      if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0) fs::remove_all(e.path(), ec);
    }
    path_ = parent / (prefix + std::to_string(::getpid()));
    fs::remove_all(path_, ec);
    EnsureDirectory(path_);
  }
  ~TempFolder() {
    std::error_code ec;
    if (!committed_) fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  // Puts the folder in place of `out` (an existing one, when forced, is moved aside first and
  // removed after, so `out` is at every moment either the old site or the new one).
  void Commit() {
    std::error_code ec;
    fs::path old;
    if (fs::exists(out_)) {
      old = path_.string() + ".old";
      fs::rename(out_, old, ec);
      if (ec) throw InputError(out_.string(), "cannot replace: " + ec.message());
    }
    fs::rename(path_, out_, ec);
    if (ec) {
      if (!old.empty()) fs::rename(old, out_);
      throw InputError(out_.string(), "cannot write: " + ec.message());
    }
    committed_ = true;
    if (!old.empty()) fs::remove_all(old, ec);
  }

 private:
  fs::path out_, path_;
  bool committed_ = false;
};

std::string Levels(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f", v);
  return text;
}

void CheckFidelity(const Fidelity& f, const std::string& source, const PublishOptions& options) {
  if (f.mean_levels <= options.max_mean_levels && f.p99_levels <= options.max_p99_levels) return;
  throw InputError(
      source,
      "its 8-bit " + options.tile_format + " planes would show it " + Levels(f.mean_levels) +
          " levels off on average and " + Levels(f.p99_levels) +
          " at the 99th percentile (bounds " + Levels(options.max_mean_levels) + " and " +
          Levels(options.max_p99_levels) + "; PSNR " + Levels(f.psnr_db) +
          " dB): a plane's range is too wide for 8 bits" +
          (options.tile_format == "jpg" ? "; --tile-format png or a higher --quality may do" : ""));
}

nlohmann::json Metadata(const PublishOptions& options, const std::string& source,
                        const TileSummary& tiles) {
  const Fidelity& f = tiles.fidelity;
  return {{"title", options.title},
          {"credit", options.credit},
          {"license", options.license},
          {"source", fs::path(source).filename().string()},
          {"generator", "ptmkit ptm publish"},
          {"fidelity",
           {{"mean_levels", f.mean_levels},
            {"p99_levels", f.p99_levels},
            {"max_levels", f.max_levels},
            {"psnr_db", f.psnr_db},
            {"samples", f.samples},
            {"mode", "default"}}}};
}

}  // namespace

PublishSummary PublishModel(const Model& model, const std::string& source, const fs::path& out,
                            const PublishOptions& options) {
  const std::unique_ptr<ModelRows> rows = ModelRowsOf(model);
  return PublishModel(*rows, source, out, options);
}

PublishSummary PublishModel(ModelRows& rows, const std::string& source, const fs::path& out,
                            const PublishOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const Model& shape = rows.Shape();
  if (shape.Learned())
    throw UsageError(source + ": ptm publish takes the polynomial bases only, this model is " + shape.KindName() +
                     " (fit with --no-learned, or a --basis of ptm, hsh4, hsh9 or hsh16)");
  if (options.tile_format != "jpg" && options.tile_format != "png")
    throw UsageError("--tile-format must be jpg or png, not '" + options.tile_format + "'");
  CheckOutputFolder(out, options.force);
  if (options.coverage && options.coverage->size() != shape.Pixels())
    throw InputError(source, "coverage has " + std::to_string(options.coverage->size()) +
                                 " pixels, the model " + std::to_string(shape.Pixels()));
  PublishSummary summary;
  summary.layout =
      LayoutFor(shape, source, options.coverage || shape.has_coverage, options.tile_format);
  CompactLayout& layout = summary.layout;
  SetPlaneRanges(rows, options.coverage, &layout, options.clip_fraction);
  summary.seconds_planes = SecondsSince(start);
  TempFolder temp(out);
  const DziGeometry geometry{shape.width, shape.height, options.tiles.tile_size,
                             options.tiles.overlap};
  summary.levels = geometry.MaxLevel() + 1;
  {
    const auto tiles_start = std::chrono::steady_clock::now();
    Progress progress("publish: tiles",
                      geometry.TileCount() * static_cast<long>(layout.images.size()),
                      options.quiet || Progress::Quiet());
    summary.tiles =
        WriteTiles(rows, options.coverage, layout, temp.path(), options.tiles, &progress);
    summary.seconds_tiles = SecondsSince(tiles_start);
  }
  CheckFidelity(summary.tiles.fidelity, source, options);
  nlohmann::json json = CompactJson(layout, Metadata(options, source, summary.tiles));
  json["tiles"] = {{"layout", "dzi"},
                   {"tile_size", geometry.tile_size},
                   {"overlap", geometry.overlap},
                   {"levels", summary.levels}};
  for (nlohmann::json& image : json["images"])
    image["dzi"] = image["name"].get<std::string>() + ".dzi";
  // The site's bytes counted as written (walking its thousands of files took a second).
  summary.site_bytes = summary.tiles.bytes;
  for (const CompactImage& image : layout.images)
    summary.site_bytes += DziDescriptor(geometry, image.format).size();
  auto write = [&](const std::string& name, std::string_view text) {
    WriteFileAtomic(temp.path() / name, text);
    summary.site_bytes += text.size();
  };
  write("model.json", json.dump(1) + "\n");
  write("index.html", IndexHtml(options));
  for (const char* name : {"ptmkit-gl.js", "ptmkit-viewer.js", "ptmkit-viewer.css"})
    write(name, WebAssetText(name));
  write("README.txt", SiteReadme(options, layout));
  temp.Commit();
  summary.seconds = SecondsSince(start);
  return summary;
}

}  // namespace ptm::publish
