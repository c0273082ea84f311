// RTIBuilder / relight light-position files (formats.md):
//   N
//   <filename> <x> <y> <z>      (N lines; the name may hold spaces or be a Windows path)
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

namespace ptm {

struct LpEntry {
  std::string name;            // As written in the file (may be an absolute Windows path).
  Eigen::Vector3d direction;   // Unit vector (normalised on read), x right, y up, z to camera.
};

// Parses an .lp stream. `source` names the file in error messages. Throws InputError when the
// count is missing or disagrees with the lines, a line has fewer than four fields, a number does
// not parse, or a direction has zero length or is not finite.
std::vector<LpEntry> ReadLp(std::istream& in, const std::string& source);
std::vector<LpEntry> ReadLp(const std::filesystem::path& path);

// Writes with the classic locale and 17 significant digits; atomic for the path overload.
void WriteLp(std::ostream& out, const std::vector<LpEntry>& entries);
void WriteLp(const std::filesystem::path& path, const std::vector<LpEntry>& entries);

// The last path component of `name`, treating both '/' and '\\' as separators
// ("H:\\RTI\\IMG_0498.jpg" -> "IMG_0498.jpg").
std::string LpBasename(const std::string& name);

// Resolves an .lp image name: as written (relative to `lp_dir`), then by basename in `lp_dir`,
// then by basename in `images_dir` when given. Returns an empty path when nothing exists.
std::filesystem::path ResolveLpImage(const std::string& name, const std::filesystem::path& lp_dir,
                                     const std::filesystem::path& images_dir = {});

}  // namespace ptm
