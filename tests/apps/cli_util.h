// Helpers for CLI tests: run the grainlab executable, capture output and exit code.
#pragma once
#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace grainlab::testing {

struct CmdResult {
  int code = -1;
  std::string output;  ///< stdout + stderr
};

inline CmdResult runGrainlab(const std::string& args) {
  std::string cmd = std::string(GRAINLAB_EXE) + " " + args + " 2>&1";
  CmdResult r;
  std::FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.output += buf.data();
  int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

inline std::filesystem::path freshDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("grainlab_cli_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace grainlab::testing
