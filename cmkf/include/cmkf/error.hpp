#pragma once
/// @file error.hpp
/// One exception type and one precondition macro for the whole library (Sophus' ENSURE style):
/// a violated precondition throws `cmkf::Error` with a message saying what is wrong, where,
/// and with which values.
#include <fmt/core.h>

#include <stdexcept>
#include <string>

namespace cmkf {

/// Raised for violated preconditions and invalid models (not for programming bugs).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
[[noreturn]] void throw_error(const char* condition, const char* function, const std::string& what);
}  // namespace detail

}  // namespace cmkf

/// Checks a documented precondition; on failure throws cmkf::Error with the fmt-formatted
/// message, the condition text and the function name.
#define CMKF_ENSURE(condition, ...)                                               \
  do {                                                                            \
    if (!(condition)) {                                                           \
      ::cmkf::detail::throw_error(#condition, static_cast<const char*>(__func__), \
                                  ::fmt::format(__VA_ARGS__));                    \
    }                                                                             \
  } while (false)
