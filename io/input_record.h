#pragma once
/// What an output file records of a command's inputs (io::InputFile, stored
/// under /inputs by io/hdf5_file.h): the full text of small inputs, and for
/// every input its size and SHA-256 (OpenSSL's libcrypto), so that a data
/// file too large to embed is still identified exactly.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "io/run_record.h"

namespace smasim::io {

/// SHA-256 of `bytes` as 64 lower-case hex digits.
std::string sha256_hex(std::string_view bytes);

/// An input whose full text is stored; size and digest computed from it.
InputFile text_input(std::string name, std::string role, std::string source, std::string text);

/// An input identified by size and SHA-256 only (a measured data file),
/// read in pieces. Throws InputError naming the file if it cannot be read.
InputFile digest_input(std::string name, std::string role, const std::filesystem::path& path);

}  // namespace smasim::io
