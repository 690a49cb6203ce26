#pragma once
// SHA-256 (FIPS 180-4), for API tokens: the server keeps only their digests.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace asr::server {

using Sha256Digest = std::array<std::uint8_t, 32>;

Sha256Digest sha256(std::string_view data);
std::string to_hex(const Sha256Digest& d);
// Equality that takes the same time wherever the digests differ.
bool equal_in_constant_time(const Sha256Digest& a, const Sha256Digest& b);

}  // namespace asr::server
