#include "grainlab/core/error.h"

#include <cmath>
#include <fmt/format.h>

namespace grainlab {

const char* errorKindName(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::Usage: return "usage";
    case ErrorKind::Io: return "io";
    case ErrorKind::Format: return "format";
    case ErrorKind::Value: return "value";
    case ErrorKind::Numerical: return "numerical";
    case ErrorKind::Unstable: return "unstable";
    case ErrorKind::Resource: return "resource";
    case ErrorKind::Internal: return "internal";
    case ErrorKind::Interrupted: return "interrupted";
  }
  return "unknown";
}

std::string Error::format(const Info& i) {
  std::string s = fmt::format("{} error", errorKindName(i.kind));
  if (!i.file.empty()) s += ": " + i.file;
  if (!i.field.empty()) s += fmt::format(": field '{}'", i.field);
  if (!i.value.empty()) s += fmt::format(" = '{}'", i.value);
  if (!i.what.empty()) s += ": " + i.what;
  if (!i.expected.empty()) s += "; expected " + i.expected;
  return s;
}

Error::Error(Info info) : std::runtime_error(format(info)), mInfo(std::move(info)) {}
Error::Error(ErrorKind kind, std::string what) : Error(Info{kind, {}, {}, {}, std::move(what), {}}) {}

void throwIo(const std::string& file, const std::string& what) {
  throw Error(Error::Info{ErrorKind::Io, file, {}, {}, what, {}});
}
void throwFormat(const std::string& file, const std::string& field, const std::string& value,
                 const std::string& what, const std::string& expected) {
  throw Error(Error::Info{ErrorKind::Format, file, field, value, what, expected});
}
void throwValue(const std::string& file, const std::string& field, const std::string& value,
                const std::string& what, const std::string& expected) {
  throw Error(Error::Info{ErrorKind::Value, file, field, value, what, expected});
}

void requireFinite(double v, const std::string& field, const std::string& file) {
  if (!std::isfinite(v)) throwValue(file, field, fmt::format("{}", v), "not a finite number", "a finite number");
}

void requireInRange(double v, double lo, double hi, const std::string& field, const std::string& file) {
  requireFinite(v, field, file);
  if (v < lo || v > hi)
    throwValue(file, field, fmt::format("{}", v), "out of range", fmt::format("a value in [{}, {}]", lo, hi));
}

}  // namespace grainlab
