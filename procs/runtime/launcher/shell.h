#pragma once
// Command lines for a shell: quoting, and the command that runs a rig process on a host
// reached over ssh.

#include <string>
#include <vector>

namespace ems::launcher {

// One POSIX-shell word: as it is when it holds only letters, digits and _/.=:,+-@%,
// else 'text' with every ' written as '\''.
std::string ShellQuote(const std::string& word);
// argv as one shell line, every word quoted.
std::string ShellLine(const std::vector<std::string>& argv);

// The local command that runs `command` (argv; argv[0] a path valid on the host: the
// same install, e.g. a shared file system) on an ssh host, with `environment`
// (NAME=VALUE each) and in `directory` when the host has it:
//   ssh -T -o BatchMode=yes -o ServerAliveInterval=2 -o ServerAliveCountMax=3 OPTIONS
//       TARGET -- 'cd DIR; exec bash -c SCRIPT ems-host env NAME=VALUE... COMMAND...'
// SCRIPT ties the remote process to the connection: ssh's standard input is a pipe the
// launcher holds open, so when the local ssh exits (killed, or its launcher gone) or the
// link dies, the remote end reads end-of-file and SIGINTs the process, then SIGKILLs it
// after `grace_s`. The process's exit code (128 + signal when killed) is ssh's.
std::vector<std::string> SshArgv(const std::string& target, const std::vector<std::string>& options,
                                 const std::vector<std::string>& environment, const std::string& directory,
                                 const std::vector<std::string>& command, double grace_s);

}  // namespace ems::launcher
