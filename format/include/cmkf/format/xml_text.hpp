#pragma once
/// @file xml_text.hpp
/// The pieces every XML writer of the suite shares (the SVG figures, the JUnit report): the
/// predefined entity of a markup character, and the decoding of one multi-byte UTF-8
/// sequence. What a writer does with a byte XML 1.0 cannot carry is its own policy.
#include <cstddef>
#include <optional>
#include <string_view>

namespace cmkf::io {

/// The predefined entity of `&`, `<`, `>`, `"` and `'`; nullptr for any other character.
const char* xml_entity(char c);

/// One multi-byte UTF-8 character: its length in bytes (2 to 4) and its code point.
struct Utf8Char {
  std::size_t length = 0;
  char32_t code_point = 0;
};

/// The character whose lead byte is text[i] (>= 0x80) if the bytes from i are a well-formed
/// UTF-8 sequence (RFC 3629: every continuation byte, the shortest form, no surrogate,
/// nothing beyond U+10FFFF); nullopt otherwise.
/// @pre i < text.size().
std::optional<Utf8Char> decode_utf8(std::string_view text, std::size_t i);

}  // namespace cmkf::io
