#include "grainlab/core/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <fstream>
#include <unistd.h>

#include "grainlab/core/error.h"

namespace grainlab {
namespace fs = std::filesystem;

std::string readTextFile(const std::string& path, std::uint64_t maxBytes) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throwIo(path, "file does not exist");
  if (fs::is_directory(path, ec)) throwIo(path, "is a directory, expected a file");
  auto size = fs::file_size(path, ec);
  if (ec) throwIo(path, "cannot determine file size: " + ec.message());
  if (size > maxBytes)
    throw Error(Error::Info{ErrorKind::Resource, path, "size", std::to_string(size), "file too large",
                            fmt::format("at most {} bytes", maxBytes)});
  std::ifstream in(path, std::ios::binary);
  if (!in) throwIo(path, std::string("cannot open for reading: ") + std::strerror(errno));
  std::string s(size, '\0');
  in.read(s.data(), static_cast<std::streamsize>(size));
  if (static_cast<std::uint64_t>(in.gcount()) != size) throwIo(path, "short read");
  return s;
}

namespace {
std::string makeTempName(const std::string& finalPath) {
  static std::atomic<unsigned> counter{0};
  fs::path p(finalPath);
  std::string name = fmt::format(".{}.tmp{}.{}", p.filename().string(), static_cast<long>(::getpid()), counter++);
  return (p.parent_path() / name).string();
}
}  // namespace

void writeTextFileAtomic(const std::string& path, const std::string& content) {
  AtomicOutput out(path);
  {
    int fd = ::open(out.tempPath().c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) throwIo(path, std::string("cannot open for writing: ") + std::strerror(errno));
    const char* p = content.data();
    std::size_t left = content.size();
    while (left > 0) {
      ssize_t n = ::write(fd, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        int e = errno;
        ::close(fd);
        throwIo(path, std::string("write failed: ") + std::strerror(e));
      }
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    ::fsync(fd);
    if (::close(fd) != 0) throwIo(path, std::string("close failed: ") + std::strerror(errno));
  }
  out.commit();
}

AtomicOutput::AtomicOutput(std::string finalPath) : mFinal(std::move(finalPath)), mTemp(makeTempName(mFinal)) {
  fs::path parent = fs::path(mFinal).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) throwIo(mFinal, "output folder does not exist: " + parent.string());
}

AtomicOutput::~AtomicOutput() {
  if (!mCommitted) {
    std::error_code ec;
    fs::remove(mTemp, ec);
  }
}

void AtomicOutput::commit() {
  std::error_code ec;
  if (!fs::exists(mTemp, ec)) throwIo(mFinal, "writer produced no file");
  fs::rename(mTemp, mFinal, ec);
  if (ec) throwIo(mFinal, "cannot rename temporary file into place: " + ec.message());
  mCommitted = true;
}

void ensureDirectory(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throwIo(dir, "cannot create directory" + (ec ? ": " + ec.message() : std::string()));
}

}  // namespace grainlab
