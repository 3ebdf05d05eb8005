// Placeholder translation unit so the tumbler::imaging target exists before its first source lands.
// Remove once imaging/src holds real sources.
namespace tumbler::imaging {
const char* LibraryName() { return "imaging"; }
}  // namespace tumbler::imaging
