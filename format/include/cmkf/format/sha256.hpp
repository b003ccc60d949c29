#pragma once
/// @file sha256.hpp
/// SHA-256 (FIPS 180-4, "Secure Hash Standard", NIST 2015, sections 4.1.2, 4.2.2, 5.1.1, 6.2)
/// for the campaign's file records (file_records.hpp) and the report's manifest: a small
/// self-contained implementation, so that neither needs a crypto library. It is a checksum of
/// the files, not a signature: it shows that the files are the ones the campaign wrote and the
/// report was made from (`sha256sum -c manifest.sha256`).
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace cmkf::io {

/// Incremental SHA-256. update() any number of times, then digest() once.
class Sha256 {
 public:
  Sha256();
  /// Appends bytes to the message. @throws std::logic_error after digest().
  Sha256& update(std::string_view bytes);
  /// Pads (FIPS 180-4 section 5.1.1) and returns the 32-byte hash. @throws std::logic_error
  /// when called twice.
  std::array<std::uint8_t, 32> digest();
  /// digest() as 64 lowercase hex digits (the `sha256sum` format).
  std::string hex_digest();

 private:
  void compress(const std::uint8_t* block);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t length_bytes_ = 0;
  bool finished_ = false;
};

/// SHA-256 of a byte string as 64 lowercase hex digits.
std::string sha256_hex(std::string_view bytes);

/// SHA-256 of a file's bytes as 64 lowercase hex digits.
/// @throws io::InputError located at the file (`PATH:0: cannot open`, or `cannot read`).
std::string sha256_file_hex(const std::filesystem::path& path);

}  // namespace cmkf::io
