#include "cmkf/error.hpp"

namespace cmkf::detail {

void throw_error(const char* condition, const char* function, const std::string& what) {
  throw Error(fmt::format("{} (in {}: `{}` failed)", what, function, condition));
}

}  // namespace cmkf::detail
