// Base64 (RFC 4648, standard alphabet, with padding) through OpenSSL's EVP_EncodeBlock: images
// inline in viewer pages and model requests.
#pragma once

#include <openssl/evp.h>

#include <algorithm>
#include <cstddef>
#include <string>
#include <string_view>

namespace gptpolicy {

inline std::string base64_encode(std::string_view bytes) {
  // EVP_EncodeBlock takes an int length: encode in chunks of whole 3-byte groups.
  constexpr std::size_t chunk = std::size_t{3} << 20;
  std::string out((bytes.size() + 2) / 3 * 4, '\0');
  std::size_t written = 0;
  for (std::size_t at = 0; at < bytes.size(); at += chunk) {
    const std::size_t n = std::min(chunk, bytes.size() - at);
    written += static_cast<std::size_t>(EVP_EncodeBlock(
        reinterpret_cast<unsigned char*>(out.data() + written),
        reinterpret_cast<const unsigned char*>(bytes.data() + at), static_cast<int>(n)));
  }
  out.resize(written);
  return out;
}

}  // namespace gptpolicy
