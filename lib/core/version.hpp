#pragma once
namespace erodem {
/// project version and commit, "0.1.0+g<commit>[-dirty]" ("0.1.0" outside a git checkout),
/// written into every file's provenance and printed by every tool's --version
const char* version();
} // namespace erodem
