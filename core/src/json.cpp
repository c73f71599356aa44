#include "grainlab/core/json.h"

#include <cmath>
#include <fmt/format.h>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"

namespace grainlab {

Json readJsonFile(const std::string& path) {
  std::string text = readTextFile(path, 1ull << 28);
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    throwFormat(path, "json", {}, fmt::format("malformed JSON at byte {}: {}", e.byte, e.what()), "valid JSON");
  }
}

void writeJsonAtomic(const std::string& path, const Json& j) { writeTextFileAtomic(path, j.dump(2) + "\n"); }

namespace {
std::string dotted(const std::string& prefix, const std::string& key) { return prefix.empty() ? key : prefix + "." + key; }
}  // namespace

double jsonNumber(const Json& j, const std::string& key, const std::string& file, const std::string& prefix) {
  if (!j.is_object() || !j.contains(key)) throwFormat(file, dotted(prefix, key), {}, "missing key", "a number");
  const Json& v = j.at(key);
  if (!v.is_number()) throwFormat(file, dotted(prefix, key), v.dump(), "not a number", "a number");
  double d = v.get<double>();
  if (!std::isfinite(d)) throwValue(file, dotted(prefix, key), v.dump(), "not finite", "a finite number");
  return d;
}

double jsonNumberOr(const Json& j, const std::string& key, double fallback, const std::string& file,
                    const std::string& prefix) {
  if (!j.is_object() || !j.contains(key)) return fallback;
  return jsonNumber(j, key, file, prefix);
}

std::string jsonString(const Json& j, const std::string& key, const std::string& file, const std::string& prefix) {
  if (!j.is_object() || !j.contains(key)) throwFormat(file, dotted(prefix, key), {}, "missing key", "a string");
  const Json& v = j.at(key);
  if (!v.is_string()) throwFormat(file, dotted(prefix, key), v.dump(), "not a string", "a string");
  return v.get<std::string>();
}

const Json& jsonObject(const Json& j, const std::string& key, const std::string& file, const std::string& prefix) {
  if (!j.is_object() || !j.contains(key)) throwFormat(file, dotted(prefix, key), {}, "missing key", "an object");
  const Json& v = j.at(key);
  if (!v.is_object()) throwFormat(file, dotted(prefix, key), v.dump(), "not an object", "an object");
  return v;
}

}  // namespace grainlab
