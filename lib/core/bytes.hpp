#pragma once
// Little-endian byte writing and bounds-checked reading. Every read checks the bytes actually
// present first, so a declared count can never make us read or allocate past the end.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.hpp"

namespace mmm {

static_assert(std::endian::native == std::endian::little, "mmm is written for little-endian hosts");

using Bytes = std::vector<std::uint8_t>;
using ByteSpan = std::span<const std::uint8_t>;

class ByteWriter {
 public:
  explicit ByteWriter(Bytes& out) : out_(out) {}
  template <class T>
  void put(T value) {
    static_assert(std::is_arithmetic_v<T>);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&value);
    out_.insert(out_.end(), p, p + sizeof(T));
  }
  void bytes(ByteSpan b) { out_.insert(out_.end(), b.begin(), b.end()); }
  std::size_t size() const { return out_.size(); }

 private:
  Bytes& out_;
};

// Reads from a span; `base` is the offset of the span's first byte in the file, so that errors
// name absolute file offsets.
class ByteReader {
 public:
  ByteReader(ByteSpan data, std::string file, std::uint64_t base = 0)
      : data_(data), file_(std::move(file)), base_(base) {}

  template <class T>
  T get(const char* what) {
    static_assert(std::is_arithmetic_v<T>);
    need(sizeof(T), what);
    T value;
    std::memcpy(&value, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  // A finite floating-point value; NaN and infinity are refused.
  template <class T>
  T getFinite(const char* what) {
    const std::uint64_t at = offset();
    T v = get<T>(what);
    if (!std::isfinite(v)) throw DataError(file_, at, std::string(what) + " is not a finite number");
    return v;
  }
  ByteSpan take(std::size_t n, const char* what) {
    need(n, what);
    ByteSpan s = data_.subspan(pos_, n);
    pos_ += n;
    return s;
  }
  // Throws unless `count` elements of `elem_size` bytes are present: call before allocating.
  void need(std::uint64_t count, std::uint64_t elem_size, const char* what) const {
    if (elem_size != 0 && count > remaining() / elem_size)
      throw DataError(file_, offset(), std::string(what) + ": " + std::to_string(count) + " declared, only " +
                                           std::to_string(remaining()) + " bytes left");
  }
  void need(std::size_t n, const char* what) const {
    if (n > remaining())
      throw DataError(file_, offset(), std::string("truncated: ") + what + " needs " + std::to_string(n) +
                                           " bytes, " + std::to_string(remaining()) + " left");
  }
  std::size_t remaining() const { return data_.size() - pos_; }
  std::size_t pos() const { return pos_; }
  std::uint64_t offset() const { return base_ + pos_; }
  const std::string& file() const { return file_; }
  [[noreturn]] void fail(std::uint64_t at, const std::string& what) const { throw DataError(file_, at, what); }

 private:
  ByteSpan data_;
  std::string file_;
  std::uint64_t base_;
  std::size_t pos_ = 0;
};

}  // namespace mmm
