#pragma once

#include <cctype>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

// LCM buses: a channel may travel on its own port of the run's multicast group, so that
// only its subscribers (and its own lcm-logger) receive it; the others share the run's
// URL. The launcher picks the ports and gives every process the same plan as
// `--lcm-buses CHANNEL=PORT,...`; each bus is recorded by its own lcm-logger into
// log.<CHANNEL>.lcm beside log.lcm, and logger::LcmLogReader reads the set as one log.
namespace ems::buses {

// Where the port of "udpm://239.255.76.67:7667?ttl=0&..." starts and ends. Throws
// std::invalid_argument for a URL without a port.
inline std::pair<size_t, size_t> PortSpan(const std::string& url) {
  const size_t scheme = url.find("://");
  const size_t colon = url.find(':', scheme == std::string::npos ? 0 : scheme + 3);
  size_t end = colon == std::string::npos ? colon : colon + 1;
  while (end != std::string::npos && end < url.size() && std::isdigit(static_cast<unsigned char>(url[end]))) ++end;
  if (colon == std::string::npos || end == colon + 1) {
    throw std::invalid_argument("LCM URL '" + url + "' names no port");
  }
  return {colon + 1, end};
}

inline int PortOf(const std::string& url) {
  const auto [begin, end] = PortSpan(url);
  return std::stoi(url.substr(begin, end - begin));
}

// The URL with another port (the same group and options).
inline std::string WithPort(const std::string& url, int port) {
  const auto [begin, end] = PortSpan(url);
  return url.substr(0, begin) + std::to_string(port) + url.substr(end);
}

// Channel -> port from "CAMERAS=7668,SIM_STATE=7669". Throws std::invalid_argument
// naming a malformed entry.
inline std::map<std::string, int> Parse(const std::string& spec) {
  std::map<std::string, int> ports;
  size_t start = 0;
  while (start < spec.size()) {
    size_t comma = spec.find(',', start);
    if (comma == std::string::npos) comma = spec.size();
    const std::string entry = spec.substr(start, comma - start);
    start = comma + 1;
    if (entry.empty()) continue;
    const size_t equals = entry.find('=');
    const std::string digits = equals == std::string::npos ? "" : entry.substr(equals + 1);
    bool ok = equals != std::string::npos && equals > 0 && !digits.empty() && digits.size() <= 5;
    for (const char c : digits) ok = ok && std::isdigit(static_cast<unsigned char>(c));
    const int port = ok ? std::stoi(digits) : 0;
    if (port < 1 || port > 65535) {
      throw std::invalid_argument("--lcm-buses: expected CHANNEL=PORT (1..65535), got '" + entry + "'");
    }
    ports[entry.substr(0, equals)] = port;
  }
  return ports;
}

inline std::string Format(const std::map<std::string, int>& ports) {
  std::string spec;
  for (const auto& [channel, port] : ports) spec += (spec.empty() ? "" : ",") + channel + "=" + std::to_string(port);
  return spec;
}

}  // namespace ems::buses
