#pragma once
// SHA-256 digests of API tokens (the server keeps only the digests) and their comparison, both
// by OpenSSL: crypto is not ours to write.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace asr::server {

using Sha256Digest = std::array<std::uint8_t, 32>;

Sha256Digest sha256(std::string_view data);
std::string to_hex(const Sha256Digest& d);
// Equality that takes the same time wherever the digests differ (CRYPTO_memcmp).
bool equal_in_constant_time(const Sha256Digest& a, const Sha256Digest& b);

}  // namespace asr::server
