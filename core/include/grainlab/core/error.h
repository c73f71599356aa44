/// @file error.h
/// @brief The typed grainlab error: what is wrong (file, field, value) and what was expected.
#pragma once
#include <stdexcept>
#include <string>

namespace grainlab {

/// Error classes, each mapped to a documented process exit code by the CLI (docs/errors.md).
enum class ErrorKind {
  Usage = 2,        ///< bad command line
  Io = 3,           ///< file missing, unreadable, unwritable
  Format = 4,       ///< file content malformed (header, columns, JSON/TOML syntax, truncated)
  Value = 5,        ///< a value out of its bounds, NaN/Inf, non-physical parameter
  Numerical = 6,    ///< a computation cannot produce a trustworthy answer (singular fit, ...)
  Unstable = 7,     ///< simulation instability (NaN, blow-up, overlap), time step above critical
  Resource = 8,     ///< memory limit, too large a volume
  Internal = 9,     ///< a bug: an invariant did not hold
  Interrupted = 10, ///< stopped by SIGINT/SIGTERM (a long run wrote a checkpoint first, docs/checkpoint.md)
};

const char* errorKindName(ErrorKind kind);

/// The exception every grainlab module throws for a problem the user can act on.
/// The message reads: "<kind> error: <file>: field '<field>' = '<value>': <what>; expected <expected>".
class Error : public std::runtime_error {
 public:
  struct Info {
    ErrorKind kind = ErrorKind::Value;
    std::string file;      ///< file (or object) concerned; empty if none
    std::string field;     ///< field / column / key / parameter concerned
    std::string value;     ///< the offending value as text
    std::string what;      ///< what is wrong
    std::string expected;  ///< what was expected
  };
  explicit Error(Info info);
  Error(ErrorKind kind, std::string what);

  ErrorKind kind() const noexcept { return mInfo.kind; }
  const std::string& file() const noexcept { return mInfo.file; }
  const std::string& field() const noexcept { return mInfo.field; }
  const std::string& value() const noexcept { return mInfo.value; }
  const std::string& expected() const noexcept { return mInfo.expected; }
  const Info& info() const noexcept { return mInfo; }
  /// Process exit code for this error (the ErrorKind value).
  int exitCode() const noexcept { return static_cast<int>(mInfo.kind); }

 private:
  static std::string format(const Info& info);
  Info mInfo;
};

/// Convenience builders.
[[noreturn]] void throwIo(const std::string& file, const std::string& what);
[[noreturn]] void throwFormat(const std::string& file, const std::string& field, const std::string& value,
                              const std::string& what, const std::string& expected = {});
[[noreturn]] void throwValue(const std::string& file, const std::string& field, const std::string& value,
                             const std::string& what, const std::string& expected = {});

/// Checks a scalar is finite; throws a Value error naming the field otherwise.
void requireFinite(double v, const std::string& field, const std::string& file = {});
/// Checks lo <= v <= hi (and finite); throws a Value error naming the field and the bounds.
void requireInRange(double v, double lo, double hi, const std::string& field, const std::string& file = {});

}  // namespace grainlab
