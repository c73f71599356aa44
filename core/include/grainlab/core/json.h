/// @file json.h
/// @brief JSON files (nlohmann-json) with errors that name the file and key.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

namespace grainlab {

using Json = nlohmann::json;

/// Parses a JSON file; Io error if unreadable, Format error with line/column on syntax errors.
Json readJsonFile(const std::string& path);
/// Writes pretty JSON atomically.
void writeJsonAtomic(const std::string& path, const Json& j);

/// Typed access with errors naming file and dotted key: "specimen.radius".
double jsonNumber(const Json& j, const std::string& key, const std::string& file, const std::string& prefix = {});
double jsonNumberOr(const Json& j, const std::string& key, double fallback, const std::string& file,
                    const std::string& prefix = {});
std::string jsonString(const Json& j, const std::string& key, const std::string& file, const std::string& prefix = {});
const Json& jsonObject(const Json& j, const std::string& key, const std::string& file, const std::string& prefix = {});

}  // namespace grainlab
