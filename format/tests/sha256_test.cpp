// SHA-256 against the FIPS 180-4 example vectors (NIST CSRC "Examples with intermediate
// values", SHA256.pdf and SHA2_Additional.pdf) and against padding-boundary lengths checked
// with an independent implementation (Python hashlib).
#include "cmkf/format/sha256.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "cmkf/format/input_error.hpp"

namespace {

using cmkf::io::Sha256;
using cmkf::io::sha256_hex;

TEST(Sha256, Fips180ExampleVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjkl"
                       "mnopqklmnopqrlmnopqrsmnopqrstnopqrstu"),
            "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, PaddingBoundaries) {
  // 55 bytes: the length still fits in the last block; 56 and 63: padding spills into a new
  // block; 64: exactly one block of message.
  const std::pair<std::size_t, const char*> cases[] = {
      {55, "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318"},
      {56, "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a"},
      {63, "7d3e74a05d7db15bce4ad9ec0658ea98e3f06eeecf16b4c6fff2da457ddc2f34"},
      {64, "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb"},
      {119, "31eba51c313a5c08226adf18d4a359cfdfd8d2e816b13f4af952f7ea6584dcfb"},
      {120, "2f3d335432c70b580af0e8e1b3674a7c020d683aa5f73aaaedfdc55af904c21c"}};
  for (const auto& [n, hex] : cases) EXPECT_EQ(sha256_hex(std::string(n, 'a')), hex) << n;
  std::string all;
  for (int i = 0; i < 256; ++i) all.push_back(static_cast<char>(i));
  EXPECT_EQ(sha256_hex(all), "40aff2e9d2d8922e47afd4648e6967497158785fbd1da870e7110266bf944880");
}

TEST(Sha256, IncrementalEqualsOneShot) {
  std::mt19937_64 rng(0x5A256ULL);
  std::string msg(300, '\0');
  for (auto& ch : msg) ch = static_cast<char>(rng() & 0xFFU);
  const std::string whole = sha256_hex(msg);
  for (std::size_t cut1 = 0; cut1 <= msg.size(); cut1 += 7) {
    for (std::size_t cut2 = cut1; cut2 <= msg.size(); cut2 += 29) {
      Sha256 h;
      h.update(std::string_view(msg).substr(0, cut1));
      h.update(std::string_view(msg).substr(cut1, cut2 - cut1));
      h.update(std::string_view(msg).substr(cut2));
      ASSERT_EQ(h.hex_digest(), whole) << "cuts " << cut1 << ", " << cut2;
    }
  }
}

TEST(Sha256, MisuseThrows) {
  Sha256 h;
  (void)h.digest();
  EXPECT_THROW(h.update("x"), std::logic_error);
  EXPECT_THROW((void)h.digest(), std::logic_error);
}

TEST(Sha256, FileHashMatchesBytes) {
  const auto path = std::filesystem::temp_directory_path() / "cmkf_reports_sha256_test.bin";
  {
    std::ofstream out(path, std::ios::binary);
    out << "abc";
  }
  EXPECT_EQ(cmkf::io::sha256_file_hex(path),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  std::filesystem::remove(path);
  EXPECT_THROW((void)cmkf::io::sha256_file_hex(path), cmkf::io::InputError);
  try {
    (void)cmkf::io::sha256_file_hex(path);
  } catch (const cmkf::io::InputError& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ":0: cannot open");
  }
}

}  // namespace
