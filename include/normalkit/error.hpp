// nk::Error — the one exception type normalkit throws.
//
// Invalid input is reported once, at the API boundary, after a validation pass; the message
// names the element ("index 4711 of face 12 is 9001, but there are 9000 vertices"). io errors
// carry the place as "FILE:LINE: what" (text) or "FILE: byte N: what" (binary).
#pragma once

#include <stdexcept>
#include <string>

namespace nk {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace nk
