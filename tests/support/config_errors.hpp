// SPDX-License-Identifier: MIT
#pragma once
// Error-message checks of configuration readers: the message of the
// wandrec::InputError that `fn` throws ("file:line:col: key: what"), or
// "no error" when it throws none.
#include <string>

#include "common/toml_reader.hpp"

namespace wandrec::test {

template <class Fn>
std::string config_error_of(Fn&& fn) {
  try {
    fn();
  } catch (const wandrec::InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace wandrec::test
