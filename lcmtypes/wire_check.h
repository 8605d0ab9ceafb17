#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace ems::lcmtypes {

// Whether an encoded message of `type_name` (e.g. "joint_command_t", fingerprint
// included) is well-formed in its lengths: every array length and string length read
// from the wire is non-negative and fits in the bytes that are left. LCM 1.3's generated
// decoders size a vector from the wire before their bounds check, and that check's
// sizeof(T) * n overflows, so a single forged datagram can crash a subscriber; decode
// only what passes. The layouts come from lcmtypes/*.lcm, embedded at build time.
// `problem` (optional) says what is wrong. Unknown types are an error (false).
bool WireLengthsFit(const std::string& type_name, const uint8_t* data, size_t size, std::string* problem = nullptr);

}  // namespace ems::lcmtypes
