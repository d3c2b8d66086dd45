// Shared by the fuzz harnesses: inputs that could reach outside the process are skipped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace etsdre::fuzz {

/// The input as text.
inline std::string Text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// A scenario naming a model plugin would dlopen an arbitrary path: not the reader under test.
inline bool NamesAPlugin(const std::string& text) {
  return text.find("plugin") != std::string::npos;
}

}  // namespace etsdre::fuzz
