// Placeholder translation unit so the tumbler::sim target exists before its first source lands.
// Remove once sim/src holds real sources.
namespace tumbler::sim {
const char* LibraryName() { return "sim"; }
}  // namespace tumbler::sim
