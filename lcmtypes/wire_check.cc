#include "lcmtypes/wire_check.h"

#include <cctype>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "lcm_schemas.inc"

namespace ems::lcmtypes {

namespace {

struct Field {
  std::string type;  // a primitive or a struct of the package
  std::string name;
  std::vector<std::string> dims;  // a number, or a field of the same struct read before
};

using Schemas = std::map<std::string, std::vector<Field>>;

// Bytes of a primitive on the wire; 0 for string (length-prefixed) and -1 for a struct.
int PrimitiveSize(const std::string& type) {
  static const std::map<std::string, int> sizes = {{"int8_t", 1},  {"byte", 1},    {"boolean", 1},
                                                   {"int16_t", 2}, {"int32_t", 4}, {"float", 4},
                                                   {"int64_t", 8}, {"double", 8},  {"string", 0}};
  const auto found = sizes.find(type);
  return found == sizes.end() ? -1 : found->second;
}

std::string StripComments(const std::string& text) {
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text.compare(i, 2, "//") == 0) {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (text.compare(i, 2, "/*") == 0) {
      const size_t end = text.find("*/", i + 2);
      i = end == std::string::npos ? text.size() : end + 1;
      continue;
    }
    if (i < text.size()) out += text[i];
  }
  return out;
}

// The subset of the LCM grammar lcmtypes/ uses: package; struct NAME { TYPE NAME[DIM]...;
// const TYPE NAME = VALUE; }.
Schemas Parse(const std::string& source) {
  Schemas schemas;
  const std::string text = StripComments(source);
  std::vector<std::string> tokens;
  std::string token;
  for (char c : text) {
    if (std::isspace(static_cast<unsigned char>(c))) {
      if (!token.empty()) tokens.push_back(token), token.clear();
    } else if (c == '{' || c == '}' || c == ';' || c == '[' || c == ']' || c == '=' || c == ',') {
      if (!token.empty()) tokens.push_back(token), token.clear();
      tokens.push_back(std::string(1, c));
    } else {
      token += c;
    }
  }
  if (!token.empty()) tokens.push_back(token);
  size_t i = 0;
  auto next = [&]() -> const std::string& {
    if (i >= tokens.size()) throw std::logic_error("lcm schemas: unexpected end");
    return tokens[i++];
  };
  while (i < tokens.size()) {
    const std::string word = next();
    if (word == "package") {
      while (next() != ";") {
      }
      continue;
    }
    if (word != "struct") throw std::logic_error("lcm schemas: expected struct, got " + word);
    const std::string name = next();
    if (next() != "{") throw std::logic_error("lcm schemas: expected { after " + name);
    std::vector<Field>& fields = schemas[name];
    for (std::string t = next(); t != "}"; t = next()) {
      if (t == "const") {
        while (next() != ";") {
        }
        continue;
      }
      Field field;
      field.type = t;
      field.name = next();
      for (std::string s = next(); s != ";"; s = next()) {
        if (s != "[") throw std::logic_error("lcm schemas: unexpected " + s + " in " + name);
        field.dims.push_back(next());
        if (next() != "]") throw std::logic_error("lcm schemas: expected ] in " + name);
      }
      fields.push_back(field);
    }
  }
  return schemas;
}

const Schemas& AllSchemas() {
  static const Schemas schemas = Parse(kLcmSchemas);
  return schemas;
}

class Walker {
 public:
  Walker(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  // Checks the struct at the cursor; false (with problem_) when a length does not fit.
  bool Struct(const std::string& type, int depth) {
    if (depth > 8) return Fail("nesting deeper than 8");
    const auto schema = AllSchemas().find(type);
    if (schema == AllSchemas().end()) return Fail("unknown type " + type);
    std::map<std::string, int64_t> integers;  // this struct's integer fields read so far
    for (const Field& field : schema->second) {
      int64_t count = 1;
      for (const std::string& dim : field.dims) {
        int64_t n = 0;
        if (std::isdigit(static_cast<unsigned char>(dim[0]))) {
          n = std::stoll(dim);
        } else {
          const auto value = integers.find(dim);
          if (value == integers.end()) return Fail(type + "." + field.name + ": length field " + dim + " unknown");
          n = value->second;
        }
        if (n < 0) return Fail(type + "." + field.name + ": length " + std::to_string(n) + " is negative");
        // Every element takes at least a byte: more elements than bytes left cannot fit.
        if (n > 0 && count > static_cast<int64_t>(Left()) / n) {
          return Fail(type + "." + field.name + ": " + std::to_string(n) + " elements do not fit in " +
                      std::to_string(Left()) + " bytes");
        }
        count *= n;
      }
      const int size = PrimitiveSize(field.type);
      if (size > 0) {
        if (count > static_cast<int64_t>(Left()) / size) {
          return Fail(type + "." + field.name + ": " + std::to_string(count) + " x " + std::to_string(size) +
                      " bytes do not fit in " + std::to_string(Left()));
        }
        if (field.dims.empty() &&
            (field.type == "int8_t" || field.type == "int16_t" || field.type == "int32_t" || field.type == "int64_t")) {
          integers[field.name] = ReadInteger(size);
        } else {
          position_ += static_cast<size_t>(count) * size;
        }
      } else if (size == 0) {  // strings: int32 length (with the terminating 0), then the bytes
        for (int64_t k = 0; k < count; ++k) {
          if (Left() < 4) return Fail(type + "." + field.name + ": string length cut off");
          const int64_t length = ReadInteger(4);
          if (length < 0 || length > static_cast<int64_t>(Left())) {
            return Fail(type + "." + field.name + ": string of " + std::to_string(length) + " bytes does not fit in " +
                        std::to_string(Left()));
          }
          position_ += static_cast<size_t>(length);
        }
      } else {
        for (int64_t k = 0; k < count; ++k) {
          if (!Struct(field.type, depth + 1)) return false;
        }
      }
    }
    return true;
  }

  size_t Left() const { return size_ - position_; }
  void Skip(size_t n) { position_ += n; }
  const std::string& problem() const { return problem_; }

 private:
  bool Fail(const std::string& problem) {
    problem_ = problem;
    return false;
  }
  // Big-endian, sign-extended; the caller checked the bytes are there.
  int64_t ReadInteger(int size) {
    uint64_t value = 0;
    for (int k = 0; k < size; ++k) value = (value << 8) | data_[position_ + k];
    position_ += size;
    const int shift = 64 - 8 * size;
    return static_cast<int64_t>(value << shift) >> shift;
  }

  const uint8_t* data_;
  size_t size_;
  size_t position_ = 0;
  std::string problem_;
};

}  // namespace

bool WireLengthsFit(const std::string& type_name, const uint8_t* data, size_t size, std::string* problem) {
  Walker walker(data, size);
  if (size < 8) {
    if (problem) *problem = "shorter than the 8-byte fingerprint";
    return false;
  }
  walker.Skip(8);
  const bool ok = walker.Struct(type_name, 0);
  if (!ok && problem) *problem = walker.problem();
  return ok;
}

}  // namespace ems::lcmtypes
