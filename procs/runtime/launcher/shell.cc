#include "procs/runtime/launcher/shell.h"

#include <cstdio>

namespace ems::launcher {

std::string ShellQuote(const std::string& word) {
  const bool plain = !word.empty() && word.find_first_not_of(
                                          "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                          "0123456789_/.=:,+-@%") == std::string::npos;
  if (plain) return word;
  std::string out = "'";
  for (const char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string ShellLine(const std::vector<std::string>& argv) {
  std::string line;
  for (const std::string& word : argv) line += (line.empty() ? "" : " ") + ShellQuote(word);
  return line;
}

std::vector<std::string> SshArgv(const std::string& target, const std::vector<std::string>& options,
                                 const std::vector<std::string>& environment, const std::string& directory,
                                 const std::vector<std::string>& command, double grace_s) {
  char grace[32];
  std::snprintf(grace, sizeof(grace), "%g", grace_s);
  // fd 3 is ssh's standard input (the launcher's pipe); the process itself reads none.
  const std::string script =
      "exec 3<&0; \"$@\" </dev/null & child=$!; "
      "( while read -r _ <&3; do :; done; kill -INT \"$child\" 2>/dev/null; sleep " +
      std::string(grace) +
      "; kill -KILL \"$child\" 2>/dev/null ) & watcher=$!; "
      "wait \"$child\"; status=$?; kill \"$watcher\" 2>/dev/null; exit \"$status\"";
  std::vector<std::string> remote = {"exec", "bash", "-c", script, "ems-host", "env"};
  remote.insert(remote.end(), environment.begin(), environment.end());
  remote.insert(remote.end(), command.begin(), command.end());
  std::vector<std::string> argv = {
      "ssh", "-T", "-o", "BatchMode=yes", "-o", "ServerAliveInterval=2", "-o", "ServerAliveCountMax=3"};
  argv.insert(argv.end(), options.begin(), options.end());
  const std::string cd = directory.empty() ? "" : "cd " + ShellQuote(directory) + " 2>/dev/null; ";
  argv.insert(argv.end(), {target, "--", cd + ShellLine(remote)});
  return argv;
}

}  // namespace ems::launcher
