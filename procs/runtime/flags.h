#pragma once

#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace ems::procs {

// Minimal `--name value` / `--name=value` / `--switch` parsing for the mains. Unknown
// flags, missing values and malformed numbers throw std::invalid_argument naming the
// flag; `--help` prints `usage` and exits 0.
class Flags {
 public:
  Flags(int argc, char** argv, const char* usage, std::set<std::string> valued, std::set<std::string> switches);

  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  std::string Get(const std::string& name, const std::string& fallback) const;
  int GetInt(const std::string& name, int fallback) const;
  long long GetInt64(const std::string& name, long long fallback) const;
  double GetDouble(const std::string& name, double fallback) const;
  // "true"/"1" or "false"/"0".
  bool GetBool(const std::string& name, bool fallback) const;
  // A comma-separated list; empty items are dropped.
  std::vector<std::string> GetList(const std::string& name, const std::vector<std::string>& fallback) const;
  // One of `choices`; anything else throws naming them.
  std::string GetChoice(const std::string& name, const std::string& fallback,
                        const std::vector<std::string>& choices) const;
  // Every value a repeatable flag was given, in order (Get returns the last).
  std::vector<std::string> GetAll(const std::string& name) const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::map<std::string, std::string> values_;
  std::map<std::string, std::vector<std::string>> all_values_;
  std::vector<std::string> positional_;
};

// The skeleton of every main: runs `body` (flags, then the node or the work) and returns
// its exit code. An exception ends it with "NAME: what" on stderr and exit code 2, a usage
// or configuration error: the launcher stops the run rather than respawn a process that
// exits with 2. Tools whose failures can be passing (a missing file, a failed run) use
// RunTool, which keeps 2 for std::invalid_argument and gives 1 for any other exception.
int RunMain(const char* name, const std::function<int()>& body);
int RunTool(const char* name, const std::function<int()>& body);

// Splits "a,b,,c" into {"a", "b", "c"}.
std::vector<std::string> SplitCommaList(const std::string& text);

}  // namespace ems::procs
