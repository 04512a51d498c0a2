#include "core/version.hpp"
#include "erodem_git_version.h" // generated at build time (cmake/git_version.cmake)
namespace erodem {
const char* version() {
  return ERODEM_GIT_VERSION;
}
} // namespace erodem
