// SHA-256 through OpenSSL's EVP interface.
#pragma once

#include <string>
#include <string_view>

namespace grop {

// Lower-case hex digest (64 characters) of `data`.
std::string Sha256Hex(std::string_view data);

}  // namespace grop
