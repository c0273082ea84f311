// Each subcommand lives in its own file and registers itself on the `ptm` CLI. A command's
// callback parses nothing itself (CLI11 does), checks its options, calls one library entry
// point and prints a summary; failures are thrown as ptm::Error and mapped to exit codes.
#pragma once

#include <CLI/CLI.hpp>

namespace ptm {

void AddSimulateCommand(CLI::App& app);
void AddCaptureCommand(CLI::App& app);
void AddFitCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddInfoCommand(CLI::App& app);
void AddEvaluateCommand(CLI::App& app);
void AddLightsCommand(CLI::App& app);
void AddRegisterCommand(CLI::App& app);
void AddViewCommand(CLI::App& app);
void AddBenchCommand(CLI::App& app);
void AddPublishCommand(CLI::App& app);

}  // namespace ptm
