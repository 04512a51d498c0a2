#include "core/version.hpp"
namespace erodem {
const char* version() {
  return ERODEM_VERSION;
}
} // namespace erodem
