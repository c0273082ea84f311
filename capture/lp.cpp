#include "capture/lp.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <locale>
#include <sstream>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"

namespace ptm {
namespace fs = std::filesystem;

namespace {
constexpr long kMaxLights = 100000;  // Far above any real capture; bounds the allocation.

std::string Trim(const std::string& s) {
  size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  size_t e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

bool ParseDouble(const std::string& token, double* value) {
  std::istringstream in(token);
  in.imbue(std::locale::classic());
  in >> *value;
  return in && in.peek() == std::char_traits<char>::eof();
}
}  // namespace

std::vector<LpEntry> ReadLp(std::istream& in, const std::string& source) {
  std::string line;
  long count = -1;
  while (std::getline(in, line)) {
    line = Trim(line);
    if (line.empty()) continue;
    double n = 0;
    if (!ParseDouble(line, &n) || n != std::floor(n) || n < 1 || n > kMaxLights)
      throw InputError(source, "first line must be the number of lights (1.." +
                                   std::to_string(kMaxLights) + "), found '" + line.substr(0, 40) + "'");
    count = static_cast<long>(n);
    break;
  }
  if (count < 0) throw InputError(source, "empty light-position file");

  std::vector<LpEntry> entries;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    line = Trim(line);
    if (line.empty()) continue;
    if (static_cast<long>(entries.size()) == count)
      throw InputError(source, "more light lines than the count " + std::to_string(count) +
                                   " on the first line (line " + std::to_string(line_number) + ")");
    // The last three whitespace-separated fields are the numbers; the rest is the name.
    double xyz[3];
    std::string name = line;
    for (int k = 2; k >= 0; --k) {
      size_t end = name.find_last_not_of(" \t");
      if (end == std::string::npos) break;
      size_t begin = name.find_last_of(" \t", end);
      if (begin == std::string::npos || !ParseDouble(name.substr(begin + 1, end - begin), &xyz[k]))
        throw InputError(source, "line " + std::to_string(line_number) +
                                     ": expected '<image> <x> <y> <z>', found '" + line.substr(0, 80) + "'");
      name = name.substr(0, begin);
    }
    name = Trim(name);
    if (name.empty())
      throw InputError(source, "line " + std::to_string(line_number) + ": missing image name");
    Eigen::Vector3d d(xyz[0], xyz[1], xyz[2]);
    double norm = d.norm();
    if (!std::isfinite(norm) || norm < 1e-12)
      throw InputError(source, "line " + std::to_string(line_number) +
                                   ": light direction is zero or not finite");
    // Already-unit vectors are kept bit for bit, so write-then-read round trips exactly.
    entries.push_back({name, std::abs(norm - 1.0) > 1e-14 ? Eigen::Vector3d(d / norm) : d});
  }
  if (static_cast<long>(entries.size()) != count)
    throw InputError(source, "the first line says " + std::to_string(count) + " lights but " +
                                 std::to_string(entries.size()) + " light lines follow");
  return entries;
}

std::vector<LpEntry> ReadLp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open light-position file");
  return ReadLp(in, path.string());
}

void WriteLp(std::ostream& out, const std::vector<LpEntry>& entries) {
  out.imbue(std::locale::classic());
  out << entries.size() << "\n" << std::setprecision(17);
  for (const LpEntry& e : entries)
    out << e.name << " " << e.direction.x() << " " << e.direction.y() << " " << e.direction.z() << "\n";
}

void WriteLp(const fs::path& path, const std::vector<LpEntry>& entries) {
  WriteStreamAtomic(path, [&](std::ostream& out) { WriteLp(out, entries); });
}

std::string LpBasename(const std::string& name) {
  size_t slash = name.find_last_of("/\\");
  return slash == std::string::npos ? name : name.substr(slash + 1);
}

fs::path ResolveLpImage(const std::string& name, const fs::path& lp_dir, const fs::path& images_dir) {
  std::error_code ec;
  bool windows_path = name.find('\\') != std::string::npos ||
                      (name.size() > 1 && name[1] == ':');
  if (!windows_path) {
    fs::path as_written = fs::path(name).is_absolute() ? fs::path(name) : lp_dir / name;
    if (fs::is_regular_file(as_written, ec)) return as_written;
  }
  std::string base = LpBasename(name);
  if (fs::is_regular_file(lp_dir / base, ec)) return lp_dir / base;
  if (!images_dir.empty() && fs::is_regular_file(images_dir / base, ec)) return images_dir / base;
  return {};
}

}  // namespace ptm
