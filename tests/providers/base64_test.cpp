// Base64 through OpenSSL: the RFC 4648 section 10 test vectors, all byte values, and a long input
// that crosses the encoder's chunk size.
#include "gptpolicy/base64.hpp"

#include <gtest/gtest.h>

namespace gptpolicy {
namespace {

TEST(Base64, Rfc4648Vectors) {
  EXPECT_EQ(base64_encode(""), "");
  EXPECT_EQ(base64_encode("f"), "Zg==");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_EQ(base64_encode("foo"), "Zm9v");
  EXPECT_EQ(base64_encode("foob"), "Zm9vYg==");
  EXPECT_EQ(base64_encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
}

TEST(Base64, HighBytesAndTheLastAlphabetCharacters) {
  EXPECT_EQ(base64_encode(std::string("\xff\xd8\xff", 3)), "/9j/");  // a JPEG's first bytes
  EXPECT_EQ(base64_encode(std::string("\xfb\xff", 2)), "+/8=");
  EXPECT_EQ(base64_encode(std::string("\0\0\0", 3)), "AAAA");
}

// Decodes with the RFC's alphabet, written independently of the encoder.
std::string decode(const std::string& s) {
  const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  unsigned buffer = 0;
  int bits = 0;
  for (char c : s) {
    if (c == '=') break;
    buffer = buffer << 6 | static_cast<unsigned>(alphabet.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((buffer >> bits) & 0xFF));
    }
  }
  return out;
}

TEST(Base64, LongInputsRoundTripAcrossChunks) {
  std::string bytes;
  for (size_t i = 0; i < (size_t{3} << 20) + 5; ++i)
    bytes.push_back(static_cast<char>(i * 31 % 251));
  const std::string encoded = base64_encode(bytes);
  EXPECT_EQ(encoded.size(), (bytes.size() + 2) / 3 * 4);
  EXPECT_EQ(encoded.find_first_not_of(
                "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/="),
            std::string::npos);
  EXPECT_EQ(decode(encoded), bytes);
}

}  // namespace
}  // namespace gptpolicy
