#include "core/file_io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "core/error.hpp"

namespace mmm {
namespace {

std::string sysError() { return std::strerror(errno); }

void readAll(int fd, Bytes& out, const std::string& name) {
  std::uint8_t buf[1 << 16];
  for (;;) {
    ssize_t n = ::read(fd, buf, sizeof buf);
    if (n == 0) return;
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(ExitCode::io, name + ": read failed: " + sysError());
    }
    out.insert(out.end(), buf, buf + n);
  }
}

void writeAll(int fd, ByteSpan data, const std::string& name) {
  const std::uint8_t* p = data.data();
  std::size_t left = data.size();
  while (left > 0) {
    ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(ExitCode::io, name + ": write failed: " + sysError());
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

}  // namespace

Bytes readInput(const std::string& path) {
  Bytes out;
  if (isStdio(path)) {
    readAll(STDIN_FILENO, out, "<stdin>");
    return out;
  }
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(ExitCode::no_input, path + ": cannot open: " + sysError());
  struct stat st {};
  if (::fstat(fd, &st) == 0) {
    if (S_ISDIR(st.st_mode)) {
      ::close(fd);
      throw Error(ExitCode::no_input, path + ": is a directory");
    }
    if (S_ISREG(st.st_mode)) out.reserve(static_cast<std::size_t>(st.st_size));
  }
  try {
    readAll(fd, out, path);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  return out;
}

void writeOutput(const std::string& path, ByteSpan data, bool binary) {
  if (isStdio(path)) {
    if (binary && ::isatty(STDOUT_FILENO))
      throw UsageError("refusing to write binary data to a terminal; redirect stdout or use -o FILE");
    writeAll(STDOUT_FILENO, data, "<stdout>");
    return;
  }
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string name = ".";  // (built by appends: GCC 12 warns, wrongly, on "." + std::string)
  name += target.filename().string();
  name += ".tmp.XXXXXX";
  std::string tmpl = (dir / name).string();
  int fd = ::mkstemp(tmpl.data());
  if (fd < 0) throw Error(ExitCode::cant_create, path + ": cannot create: " + sysError());
  try {
    writeAll(fd, data, path);
    if (::fsync(fd) != 0) throw Error(ExitCode::io, path + ": fsync failed: " + sysError());
    // mkstemp makes 0600 files; outputs get the usual 0666 less umask.
    mode_t mask = ::umask(0);
    ::umask(mask);
    ::fchmod(fd, 0666 & ~mask);
    if (::close(fd) != 0) {
      fd = -1;
      throw Error(ExitCode::io, path + ": close failed: " + sysError());
    }
    fd = -1;
    if (::rename(tmpl.c_str(), path.c_str()) != 0)
      throw Error(ExitCode::cant_create, path + ": cannot rename into place: " + sysError());
  } catch (...) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmpl.c_str());
    throw;
  }
}

std::string extensionOf(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace mmm
