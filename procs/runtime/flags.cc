#include "procs/runtime/flags.h"

#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace ems::procs {

Flags::Flags(int argc, char** argv, const char* usage, std::set<std::string> valued, std::set<std::string> switches) {
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(usage, stdout);
      std::exit(0);
    }
    if (arg.rfind("--", 0) != 0) {
      positional_.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2), value;
    const size_t equals = name.find('=');
    const bool inline_value = equals != std::string::npos;
    if (inline_value) {
      value = name.substr(equals + 1);
      name = name.substr(0, equals);
    }
    if (switches.count(name)) {
      if (inline_value) throw std::invalid_argument("flag --" + name + " takes no value");
      values_[name] = "1";
    } else if (valued.count(name)) {
      if (!inline_value) {
        if (i + 1 >= argc) throw std::invalid_argument("flag --" + name + " needs a value");
        // "--set --out DIR" must not take "--out" as the value and lose the flag.
        if (std::string(argv[i + 1]).rfind("--", 0) == 0) {
          throw std::invalid_argument("flag --" + name + " needs a value, got the flag " + argv[i + 1]);
        }
        value = argv[++i];
      }
      values_[name] = value;
      all_values_[name].push_back(value);
    } else {
      throw std::invalid_argument("unknown flag --" + name + " (see --help)");
    }
  }
}

std::vector<std::string> Flags::GetAll(const std::string& name) const {
  const auto it = all_values_.find(name);
  return it == all_values_.end() ? std::vector<std::string>{} : it->second;
}

std::string Flags::Get(const std::string& name, const std::string& fallback) const {
  const auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

long long Flags::GetInt64(const std::string& name, long long fallback) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  size_t used = 0;
  long long value = 0;
  try {
    value = std::stoll(it->second, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != it->second.size() || it->second.empty()) {
    throw std::invalid_argument("flag --" + name + " expects an integer, got '" + it->second + "'");
  }
  return value;
}

int Flags::GetInt(const std::string& name, int fallback) const { return static_cast<int>(GetInt64(name, fallback)); }

double Flags::GetDouble(const std::string& name, double fallback) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  size_t used = 0;
  double value = 0;
  try {
    value = std::stod(it->second, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != it->second.size() || it->second.empty()) {
    throw std::invalid_argument("flag --" + name + " expects a number, got '" + it->second + "'");
  }
  return value;
}

bool Flags::GetBool(const std::string& name, bool fallback) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  if (it->second == "true" || it->second == "1") return true;
  if (it->second == "false" || it->second == "0") return false;
  throw std::invalid_argument("flag --" + name + " expects true or false, got '" + it->second + "'");
}

std::vector<std::string> Flags::GetList(const std::string& name, const std::vector<std::string>& fallback) const {
  const auto it = values_.find(name);
  return it == values_.end() ? fallback : SplitCommaList(it->second);
}

std::string Flags::GetChoice(const std::string& name, const std::string& fallback,
                             const std::vector<std::string>& choices) const {
  const std::string value = Get(name, fallback);
  std::string known;
  for (const std::string& choice : choices) {
    if (choice == value) return value;
    known += (known.empty() ? "" : ", ") + choice;
  }
  throw std::invalid_argument("flag --" + name + " must be one of " + known + ", got '" + value + "'");
}

std::vector<std::string> SplitCommaList(const std::string& text) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string part = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!part.empty()) parts.push_back(part);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return parts;
}

namespace {

// `body`'s exit code; a std::invalid_argument ends it with 2, any other exception with
// `failure_code`, each printed as "NAME: what".
int RunBody(const char* name, const std::function<int()>& body, int failure_code) {
  try {
    return body();
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "%s: %s\n", name, error.what());
    return 2;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "%s: %s\n", name, error.what());
    return failure_code;
  }
}

}  // namespace

int RunMain(const char* name, const std::function<int()>& body) { return RunBody(name, body, 2); }

int RunTool(const char* name, const std::function<int()>& body) { return RunBody(name, body, 1); }

}  // namespace ems::procs
