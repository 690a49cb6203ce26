#pragma once
// The command line of asr-server, read with CLI11: one subcommand per job, each option declared
// once with its default, its ASR_* environment variable, its range and its help. Flags override
// the variables, which override the defaults.
#include <string>
#include <variant>
#include <vector>

#include "server/cli/config.hpp"

namespace asr::server {

struct HashTokenConfig {
  std::string token;
};

using CommandConfig = std::variant<ServeConfig, ImportConfig, SeedConfig, SimRobotConfig,
                                   HealthcheckConfig, HashTokenConfig>;

// What the command line asks for without running a command: help, the version, or a usage
// error. `text` goes to stdout for exit code 0, to stderr otherwise.
struct CliExit {
  int code = 0;
  std::string text;
};

// Parses `args` (argv without the program name). A usage error is a CliExit with code 2 whose
// text is one short message (with "did you mean …" for a near miss) and where help is.
std::variant<CommandConfig, CliExit> parse_command_line(const std::vector<std::string>& args);

// The options of one `import` (also a line of a seed manifest); throws std::invalid_argument.
ImportConfig parse_import_args(const std::vector<std::string>& args);

}  // namespace asr::server
