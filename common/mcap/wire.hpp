// Little-endian serialisation of MCAP fields (internal to common/mcap).
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "common/mcap/records.hpp"

namespace omnislam::mcap::wire {

class Out {
 public:
  std::vector<std::uint8_t> bytes;
  void u8(std::uint8_t v) { bytes.push_back(v); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void raw(std::span<const std::uint8_t> b) { bytes.insert(bytes.end(), b.begin(), b.end()); }
  void str(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  void kv(const KeyValues& m) {
    Out body;
    for (const auto& [k, v] : m) {
      body.str(k);
      body.str(v);
    }
    u32(static_cast<std::uint32_t>(body.bytes.size()));
    raw(body.bytes);
  }
  void map16_64(const std::map<std::uint16_t, std::uint64_t>& m) {
    u32(static_cast<std::uint32_t>(m.size() * 10));
    for (const auto& [k, v] : m) {
      u16(k);
      u64(v);
    }
  }
  /// Overwrites 8 bytes at `at` (a length written before its content).
  void patch_u64(std::size_t at, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) bytes[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }

 private:
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
};

/// Bounds-checked reader: every getter returns false (and reads nothing) when
/// the field does not fit in what is left.
class In {
 public:
  explicit In(std::span<const std::uint8_t> b) : b_(b) {}
  std::size_t offset() const { return pos_; }
  std::size_t left() const { return b_.size() - pos_; }
  bool skip(std::size_t n) {
    if (n > left()) return false;
    pos_ += n;
    return true;
  }
  bool u8(std::uint8_t& v) { return get(v, 1); }
  bool u16(std::uint16_t& v) { return get(v, 2); }
  bool u32(std::uint32_t& v) { return get(v, 4); }
  bool u64(std::uint64_t& v) { return get(v, 8); }
  bool str(std::string& s) {
    std::uint32_t n = 0;
    if (!u32(n) || n > left()) return false;
    s.assign(reinterpret_cast<const char*>(b_.data() + pos_), n);
    pos_ += n;
    return true;
  }
  bool bytes32(std::vector<std::uint8_t>& out) {
    std::uint32_t n = 0;
    if (!u32(n) || n > left()) return false;
    out.assign(b_.begin() + pos_, b_.begin() + pos_ + n);
    pos_ += n;
    return true;
  }
  bool span64(std::span<const std::uint8_t>& out) {
    std::uint64_t n = 0;
    if (!u64(n) || n > left()) return false;
    out = b_.subspan(pos_, n);
    pos_ += n;
    return true;
  }
  bool rest(std::vector<std::uint8_t>& out) {
    out.assign(b_.begin() + pos_, b_.end());
    pos_ = b_.size();
    return true;
  }
  bool kv(KeyValues& m) {
    std::uint32_t n = 0;
    if (!u32(n) || n > left()) return false;
    In body(b_.subspan(pos_, n));
    while (body.left() > 0) {
      std::string k, v;
      if (!body.str(k) || !body.str(v)) return false;
      m[k] = v;
    }
    pos_ += n;
    return true;
  }
  bool map16_64(std::map<std::uint16_t, std::uint64_t>& m) {
    std::uint32_t n = 0;
    if (!u32(n) || n > left() || n % 10 != 0) return false;
    for (std::uint32_t i = 0; i < n / 10; ++i) {
      std::uint16_t k = 0;
      std::uint64_t v = 0;
      u16(k);
      u64(v);
      m[k] = v;
    }
    return true;
  }

 private:
  template <class T>
  bool get(T& v, int n) {
    if (left() < static_cast<std::size_t>(n)) return false;
    std::uint64_t x = 0;
    for (int i = 0; i < n; ++i) x |= std::uint64_t(b_[pos_ + i]) << (8 * i);
    v = static_cast<T>(x);
    pos_ += n;
    return true;
  }
  std::span<const std::uint8_t> b_;
  std::size_t pos_ = 0;
};

// Record bodies (content only, without opcode and length).
void put(Out& o, const Header& r);
void put(Out& o, const Schema& r);
void put(Out& o, const Channel& r);
void put(Out& o, const ChunkIndex& r);
void put(Out& o, const Statistics& r);
void put(Out& o, const Metadata& r);

bool get(In& in, Header& r);
bool get(In& in, Schema& r);
bool get(In& in, Channel& r);
bool get(In& in, Message& r);  // data = the rest of the record
bool get(In& in, ChunkIndex& r);
bool get(In& in, Statistics& r);
bool get(In& in, Metadata& r);
bool get(In& in, Attachment& r);  // crc is checked by the caller

/// Appends <opcode><u64 length><content>.
inline void record(Out& o, Opcode op, std::span<const std::uint8_t> content) {
  o.u8(static_cast<std::uint8_t>(op));
  o.u64(content.size());
  o.raw(content);
}

}  // namespace omnislam::mcap::wire
