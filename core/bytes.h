// Little-endian byte packing for mugen's binary formats (clip files, binary PLY, takes, HID
// reports). The Reader checks every access against the end of its buffer and throws mugen::Error
// naming the file, the absolute byte offset and the field being read, so a truncated or corrupted
// file never reads past its end. load/store serve fixed layouts whose length the caller checked.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/error.h"

namespace mugen::bytes {

static_assert(std::endian::native == std::endian::little,
              "mugen's binary formats are little-endian and are read with memcpy");

// A field of a fixed layout at p (the caller checked that sizeof(T) bytes are there).
template <typename T>
inline T load(const uint8_t* p) {
  static_assert(std::is_arithmetic_v<T>);
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}
template <typename T>
inline void store(uint8_t* p, T v) {
  static_assert(std::is_arithmetic_v<T>);
  std::memcpy(p, &v, sizeof(T));
}

// A field at byte `at` of a buffer; outside it, load reads 0 and store throws, so a wrong
// offset (a device report shorter than its profile says) never touches memory out of bounds.
template <typename T>
inline T load(const uint8_t* p, size_t size, size_t at) {
  return at <= size && sizeof(T) <= size - at ? load<T>(p + at) : T{0};
}
template <typename T>
inline T load(const std::vector<uint8_t>& b, size_t at) {
  return load<T>(b.data(), b.size(), at);
}
template <typename T>
inline void store(std::vector<uint8_t>& b, size_t at, T v) {
  if (at > b.size() || sizeof(T) > b.size() - at)
    throw Error("byte buffer of " + std::to_string(b.size()) + " bytes",
                "a " + std::to_string(sizeof(T)) + "-byte field at " + std::to_string(at) + " does not fit");
  store<T>(b.data() + at, v);
}

class Writer {
 public:
  template <typename T>
  void put(T v) {
    static_assert(std::is_arithmetic_v<T>);
    const size_t at = buf_.size();
    buf_.resize(at + sizeof(T));
    std::memcpy(buf_.data() + at, &v, sizeof(T));
  }
  void putBytes(const void* p, size_t n) {
    if (n == 0) return;
    const size_t at = buf_.size();
    buf_.resize(at + n);
    std::memcpy(buf_.data() + at, p, n);
  }
  void putString(std::string_view s) {
    put<uint32_t>(static_cast<uint32_t>(s.size()));
    putBytes(s.data(), s.size());
  }
  // Overwrites a value already written (lengths and checksums known only later).
  template <typename T>
  void patch(size_t at, T v) {
    std::memcpy(buf_.data() + at, &v, sizeof(T));
  }
  size_t size() const { return buf_.size(); }
  const std::vector<uint8_t>& data() const { return buf_; }
  std::vector<uint8_t>& data() { return buf_; }

 private:
  std::vector<uint8_t> buf_;
};

class Reader {
 public:
  // `base` is the file offset of p[0], so errors give absolute offsets.
  Reader(const uint8_t* p, size_t n, std::string file, uint64_t base = 0)
      : p_(p), n_(n), file_(std::move(file)), base_(base) {}

  template <typename T>
  T get(const char* field) {
    static_assert(std::is_arithmetic_v<T>);
    need(sizeof(T), field);
    T v;
    std::memcpy(&v, p_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  const uint8_t* getBytes(size_t n, const char* field) {
    need(n, field);
    const uint8_t* q = p_ + pos_;
    pos_ += n;
    return q;
  }
  std::string getString(const char* field, uint32_t max_len) {
    const uint64_t at = offset();
    const uint32_t len = get<uint32_t>(field);
    if (len > max_len)
      throw Error(atOffset(file_, at),
                  std::string(field) + ": length " + std::to_string(len) + " exceeds " +
                      std::to_string(max_len));
    const uint8_t* q = getBytes(len, field);
    return std::string(reinterpret_cast<const char*>(q), len);
  }
  // Checks that `count` items of `item_size` bytes fit before allocating room for them, so a
  // corrupted count cannot ask for gigabytes.
  void needItems(uint64_t count, uint64_t item_size, const char* field) const {
    if (item_size != 0 && count > remaining() / item_size)
      throw Error(atOffset(file_, offset()),
                  std::string(field) + ": " + std::to_string(count) + " items of " +
                      std::to_string(item_size) + " bytes need " +
                      std::to_string(count * item_size) + " bytes, only " +
                      std::to_string(remaining()) + " remain");
  }
  uint64_t offset() const { return base_ + pos_; }
  size_t remaining() const { return n_ - pos_; }
  bool atEnd() const { return pos_ == n_; }
  const std::string& file() const { return file_; }

 private:
  void need(size_t k, const char* field) const {
    if (k > n_ - pos_)
      throw Error(atOffset(file_, offset()),
                  std::string(field) + ": needs " + std::to_string(k) + " bytes, only " +
                      std::to_string(n_ - pos_) + " remain (truncated or corrupted)");
  }
  const uint8_t* p_;
  size_t n_;
  size_t pos_ = 0;
  std::string file_;
  uint64_t base_;
};

}  // namespace mugen::bytes
