#include "io/input_record.h"

#include <openssl/evp.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <memory>

#include "io/input_error.h"

namespace smasim::io {
namespace {

struct DigestContextFree {
  void operator()(EVP_MD_CTX* c) const noexcept { EVP_MD_CTX_free(c); }
};
using DigestContext = std::unique_ptr<EVP_MD_CTX, DigestContextFree>;

DigestContext start_sha256() {
  DigestContext c(EVP_MD_CTX_new());
  if (!c || EVP_DigestInit_ex(c.get(), EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256: OpenSSL cannot start a digest");
  return c;
}

void update(EVP_MD_CTX* c, const char* data, std::size_t bytes) {
  if (bytes > 0 && EVP_DigestUpdate(c, data, bytes) != 1)
    throw std::runtime_error("SHA-256: OpenSSL digest update failed");
}

std::string finish_hex(EVP_MD_CTX* c) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int length = 0;
  if (EVP_DigestFinal_ex(c, digest.data(), &length) != 1)
    throw std::runtime_error("SHA-256: OpenSSL digest finalisation failed");
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * length);
  for (unsigned int i = 0; i < length; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 0xf];
  }
  return hex;
}

}  // namespace

std::string sha256_hex(std::string_view bytes) {
  DigestContext c = start_sha256();
  update(c.get(), bytes.data(), bytes.size());
  return finish_hex(c.get());
}

InputFile text_input(std::string name, std::string role, std::string source, std::string text) {
  InputFile f{.name = std::move(name), .role = std::move(role), .source = std::move(source)};
  f.size_bytes = text.size();
  f.sha256 = sha256_hex(text);
  f.text = std::move(text);
  return f;
}

InputFile digest_input(std::string name, std::string role, const std::filesystem::path& path) {
  InputFile f{.name = std::move(name), .role = std::move(role), .source = path.string()};
  f.text_stored = false;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(input_problem(path.string(), "", std::string("cannot be read: ") + std::strerror(errno)));
  DigestContext c = start_sha256();
  std::array<char, 1 << 16> buffer{};
  while (in) {
    in.read(buffer.data(), buffer.size());
    const auto got = static_cast<std::size_t>(in.gcount());
    update(c.get(), buffer.data(), got);
    f.size_bytes += got;
  }
  if (in.bad()) throw InputError(input_problem(path.string(), "", "read error while computing its SHA-256"));
  f.sha256 = finish_hex(c.get());
  return f;
}

}  // namespace smasim::io
