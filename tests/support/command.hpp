#pragma once
// Runs a shell command for the tests that drive the command line.
#include <string>
#include <utility>

namespace asr::test {

// Runs `cmd` through /bin/sh; returns (exit code, what it printed on stdout).
std::pair<int, std::string> run_command(const std::string& cmd);

}  // namespace asr::test
