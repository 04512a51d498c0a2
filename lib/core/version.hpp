#pragma once
namespace erodem {
/// project version (CMake project version), written into every file's provenance
const char* version();
} // namespace erodem
