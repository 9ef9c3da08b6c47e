#include <cstdlib>
#include <cxxabi.h>

#include <driftflow/attachments.hpp>
#include <driftflow/error.hpp>

namespace driftflow {

void Attachments::drop_lent() {
  for (auto it = slots_.begin(); it != slots_.end();) {
    it = it->second.lent ? slots_.erase(it) : std::next(it);
  }
}

void Attachments::throw_missing(const std::type_info& type) {
  throw Error("no stage before this one published a " + type_name(type));
}

std::string type_name(const std::type_info& type) {
  int status = 0;
  char* readable = abi::__cxa_demangle(type.name(), nullptr, nullptr, &status);
  std::string out = status == 0 && readable != nullptr ? readable : type.name();
  std::free(readable);
  return out;
}

}  // namespace driftflow
