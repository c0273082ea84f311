// ptm info FILE: a human summary of any file ptm reads.
#include <cstdio>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "model/model_io.h"

namespace ptm {

void AddInfoCommand(CLI::App& app) {
  auto files = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand("info", "Summarise model, manifest, .lp or image files");
  cmd->add_option("files", *files, "Files to describe")->required();
  cli::AddQuietFlag(cmd);
  cmd->callback([files] {
    for (const std::string& f : *files) std::printf("%s\n", DescribeFile(f).c_str());
  });
}

}  // namespace ptm
