// `ptm`: one CLI, a subcommand per pipeline stage (design.md).
#include <malloc.h>

#include <cstdio>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "capture/base/error.h"
#include "capture/base/progress.h"

int main(int argc, char** argv) {
  // Freed memory stays with the process for the next allocation: no block is mmapped (and
  // unmapped on free) and the heap is never trimmed. Fresh pages cost 1.4-2.7 ms per MiB on the
  // sandboxed machines (bench/README.md) and the register stage allocates 50-70 MB image
  // buffers per image, 0.49 -> 0.47 s per 2048x2048 image; peak memory +7% there. The fit's
  // large arrays are mmapped directly (model/large_buffer.h) and do not change.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
  CLI::App app{
      "ptmkit: photographs lit from many directions -> relightable Polynomial Texture Maps.\n"
      "Stages: simulate | capture | register | lights | fit | render | view | info | evaluate | publish. `ptm <stage> --help` for each."};
  app.require_subcommand(1);
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "No progress output on stderr");
  app.set_version_flag("--version", "ptmkit 0.1.0");
  ptm::AddSimulateCommand(app);
  ptm::AddCaptureCommand(app);
  ptm::AddFitCommand(app);
  ptm::AddRenderCommand(app);
  ptm::AddInfoCommand(app);
  ptm::AddEvaluateCommand(app);
  ptm::AddLightsCommand(app);
  ptm::AddRegisterCommand(app);
  ptm::AddViewCommand(app);
  ptm::AddBenchCommand(app);
  ptm::AddPublishCommand(app);
  app.parse_complete_callback([&] { ptm::Progress::SetQuiet(quiet || ptm::cli::QuietRequested()); });

  std::vector<std::string> args = ptm::cli::NormaliseArgs(argc, argv);
  std::vector<char*> argv_normalised;
  for (std::string& a : args) argv_normalised.push_back(a.data());
  try {
    app.parse(static_cast<int>(argv_normalised.size()), argv_normalised.data());
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    return code == 0 ? 0 : ptm::kExitUsage;
  } catch (const ptm::Error& e) {
    std::fprintf(stderr, "ptm: error: %s\n", e.what());
    return e.code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ptm: error: %s\n", e.what());
    return ptm::kExitBadInput;
  }
  return 0;
}
