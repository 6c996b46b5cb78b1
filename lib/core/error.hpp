#pragma once
// Errors carry the sysexits code the tool exits with (DESIGN.md section 2), so that the one place
// that turns exceptions into messages (mmm::runTool) never has to guess.
#include <cstdint>
#include <stdexcept>
#include <string>

namespace mmm {

enum class ExitCode : int {
  ok = 0,
  usage = 64,       // EX_USAGE: bad command line
  data = 65,        // EX_DATAERR: input file is malformed
  no_input = 66,    // EX_NOINPUT: input cannot be opened
  software = 70,    // EX_SOFTWARE: internal error (a bug)
  cant_create = 73, // EX_CANTCREAT: output cannot be created
  io = 74,          // EX_IOERR: read or write failed
};

class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const noexcept { return code_; }

 private:
  ExitCode code_;
};

// Malformed input: names the file and the byte offset of the first problem.
class DataError : public Error {
 public:
  DataError(const std::string& file, std::uint64_t offset, const std::string& what)
      : Error(ExitCode::data, file + ": byte " + std::to_string(offset) + ": " + what),
        file_(file), offset_(offset) {}
  DataError(const std::string& file, const std::string& what) : Error(ExitCode::data, file + ": " + what), file_(file) {}
  const std::string& file() const noexcept { return file_; }
  std::uint64_t offset() const noexcept { return offset_; }

 private:
  std::string file_;
  std::uint64_t offset_ = 0;
};

class UsageError : public Error {
 public:
  explicit UsageError(const std::string& what) : Error(ExitCode::usage, what) {}
};

}  // namespace mmm
