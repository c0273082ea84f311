#include "capture/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <sstream>

#include "capture/error.h"

namespace ptm {
namespace fs = std::filesystem;

namespace {
fs::path TempPathFor(const fs::path& target) {
  static std::atomic<int> counter{0};
  fs::path dir = target.parent_path();
  std::ostringstream name_stream;
  name_stream << '.' << target.stem().string() << ".tmp" << ::getpid() << '_' << counter++
              << target.extension().string();
  const std::string name = name_stream.str();
  return dir.empty() ? fs::path(name) : dir / name;
}
}  // namespace

AtomicFile::AtomicFile(const fs::path& target) : target_(target), temp_(TempPathFor(target)) {}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFile::Commit() {
  std::error_code ec;
  fs::rename(temp_, target_, ec);
  if (ec) throw InputError(target_.string(), "cannot write: " + ec.message());
  committed_ = true;
}

void WriteStreamAtomic(const fs::path& target, const std::function<void(std::ostream&)>& write) {
  AtomicFile file(target);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(target.string(), "cannot open for writing");
    write(out);
    out.flush();
    if (!out) throw InputError(target.string(), "write failed (disk full?)");
  }
  file.Commit();
}

void WriteFileAtomic(const fs::path& target, std::string_view contents) {
  WriteStreamAtomic(target, [&](std::ostream& out) {
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
  });
}

void EnsureDirectory(const fs::path& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw InputError(dir.string(), "cannot create folder");
}

}  // namespace ptm
