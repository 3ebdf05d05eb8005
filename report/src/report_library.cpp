// Placeholder translation unit so the tumbler::report target exists before its first source lands.
// Remove once report/src holds real sources.
namespace tumbler::report {
const char* LibraryName() { return "report"; }
}  // namespace tumbler::report
