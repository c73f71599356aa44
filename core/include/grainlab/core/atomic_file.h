/// @file atomic_file.h
/// @brief Whole-file text reading with clear errors, and atomic writing (temporary file + rename).
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>

namespace grainlab {

/// Reads a whole file; throws Io error naming the path if missing/unreadable, Resource if > maxBytes.
std::string readTextFile(const std::string& path, std::uint64_t maxBytes = 1ull << 31);

/// Writes `content` to `path` atomically: a temporary file in the same folder, fsync, rename.
void writeTextFileAtomic(const std::string& path, const std::string& content);

/// RAII helper for writers that need a real path (HDF5, VTK): write to tempPath(), then commit().
/// If commit() is never called (exception, early return) the temporary file is removed.
class AtomicOutput {
 public:
  explicit AtomicOutput(std::string finalPath);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  const std::string& tempPath() const { return mTemp; }
  const std::string& finalPath() const { return mFinal; }
  /// Renames the temporary file onto the final path (throws Io error on failure).
  void commit();

 private:
  std::string mFinal;
  std::string mTemp;
  bool mCommitted = false;
};

/// Creates a directory (and parents); throws Io error naming it on failure.
void ensureDirectory(const std::string& dir);

}  // namespace grainlab
